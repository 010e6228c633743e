import json

import numpy as np
import pytest
from PIL import Image

from _cli import assert_one_line_error, run_main
from _images import assert_drawn, leg_columns, png_pixels
from biped.errors import BipedError
from biped.experiments.figures import FIGURES, make_figure
from biped.experiments.learn import LearnConfig
from biped.experiments.sweep import run_sweep
from biped.sim.config import EpisodeConfig, SimConfig

pytestmark = pytest.mark.slow  # every test here runs the CLI or a learning run end to end

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def sweep_dir(tmp_path_factory):
    """A tiny sweep: one of Fig. 4's W and one of Fig. 5's, 1.5 s episodes, 8 evaluations each."""
    out = tmp_path_factory.mktemp("figures") / "sweep"
    sim = SimConfig(episode=EpisodeConfig(duration=1.5))
    run_sweep(out, ((2, 1, 1, 1), (3, 2, 1, 1)), LearnConfig(max_evals=8, executor="serial"), sim=sim, render=False)
    return out


def test_every_paper_figure_is_registered():
    assert list(FIGURES) == ["fig3", "fig4", "fig5", "fig6"]


def test_fig3_from_nothing(tmp_path, capfd):
    proc = run_main(capfd, "figure", "fig3", "--out", tmp_path / "f3.png")
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "f3.png").read_bytes()[:8] == PNG
    # the command draws what the API draws, pixel for pixel
    assert np.array_equal(png_pixels(tmp_path / "f3.png"), png_pixels(make_figure("fig3", out=tmp_path / "api.png")))


@pytest.mark.parametrize("name", ["fig4", "fig5"])
def test_weight_figures_from_a_sweep_folder(tmp_path, sweep_dir, name, capfd):
    proc = run_main(capfd, "figure", name, "--from", sweep_dir, "--out", tmp_path / f"{name}.png")
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / f"{name}.png").read_bytes()[:8] == PNG
    api = make_figure(name, source=sweep_dir, out=tmp_path / "api.png")
    assert np.array_equal(png_pixels(tmp_path / f"{name}.png"), png_pixels(api))  # what the API draws


def test_fig6_from_a_learn_folder_defaults_into_it(sweep_dir, capfd):
    run = sweep_dir / "w_3-2-1-1"
    proc = run_main(capfd, "figure", "fig6", "--from", run)
    assert proc.returncode == 0, proc.stderr
    pixels = png_pixels(run / "fig6.png")
    for row in (pixels[: pixels.shape[0] // 2], pixels[pixels.shape[0] // 2 :]):  # (a) before, (b) after
        assert_drawn(row)
        assert leg_columns(row, "right").size > 0 and leg_columns(row, "left").size > 0


def test_unknown_figure_name():
    with pytest.raises(BipedError, match="unknown figure 'fig7'"):
        make_figure("fig7")


def test_a_sweep_without_fig5_weights(tmp_path, sweep_dir):
    (tmp_path / "w_2-1-1-1").symlink_to(sweep_dir / "w_2-1-1-1")
    assert make_figure("fig4", source=tmp_path).name == "fig4.png"
    with pytest.raises(BipedError, match="holds none of fig5's runs"):
        make_figure("fig5", source=tmp_path)


@pytest.mark.parametrize(
    "args, fragment",
    [
        (("fig4", "--from", "{tmp}/missing"), "missing does not exist"),
        (("fig6", "--from", "{tmp}/missing"), "missing does not exist"),
        (("fig5",), "give it with --from DIR"),
        (("fig3", "--from", "{tmp}"), "drop --from"),
        (("fig4", "--from", "{tmp}"), "holds no sweep"),
        (("fig6", "--from", "{tmp}"), "no best.json"),
        (("fig6", "--from", "{sweep}"), "is a sweep folder; give one of its runs"),
        (("fig4", "--from", "{sweep}/w_2-1-1-1"), "is one learning run, not a sweep folder"),
        (("fig4", "--from", "{sweep}", "--out", "{tmp}/f.xyz"), "no image suffix"),
        (("fig4", "--from", "{sweep}", "--out", "{tmp}"), "is a folder"),
        (("fig7",), "invalid choice"),
    ],
)
def test_bad_figure_arguments_are_one_line_errors(tmp_path, sweep_dir, args, fragment, capfd):
    args = [a.format(tmp=tmp_path, sweep=sweep_dir) for a in args]
    assert_one_line_error(run_main(capfd, "figure", *args), fragment)


def test_a_corrupt_best_json_is_named(tmp_path, capfd):
    run = tmp_path / "sweep" / "w_1-1-1-1"
    run.mkdir(parents=True)
    (run / "best.json").write_text("{not json")
    assert_one_line_error(run_main(capfd, "figure", "fig4", "--from", tmp_path / "sweep"), "best.json is not valid JSON")


# --- what the figures draw, not only that a PNG exists ------------------------------------------


def _assert_png_of(path, figure, dpi):
    """The PNG at ``path`` is ``figure`` at ``dpi``: its size in inches times dots per inch (to the pixel)."""
    with Image.open(path) as image:
        assert image.format == "PNG"
        width, height = image.size
    want_width, want_height = figure.get_size_inches() * dpi
    assert abs(width - want_width) <= 1 and abs(height - want_height) <= 1, (image.size, (want_width, want_height))


def test_fig3_draws_the_line_search_and_the_powell_path(tmp_path, saved_figures):
    path = make_figure("fig3", out=tmp_path / "fig3.png")
    (figure,) = saved_figures
    _assert_png_of(path, figure, 150)
    line_search, powell_path = figure.axes
    labels = [line.get_label() for line in line_search.get_lines()]
    assert {"parabola 1", "parabola 2", "parabola 3"} <= set(labels)
    assert powell_path.collections  # the contour of f(x, y)
    assert powell_path.get_aspect() == 1.0


@pytest.mark.parametrize("name", ["fig4", "fig5"])
def test_weight_figures_draw_each_runs_criteria_and_fitness(tmp_path, sweep_dir, saved_figures, name):
    from biped.experiments.sweep import figure_rows, read_sweep

    path = make_figure(name, source=sweep_dir, out=tmp_path / f"{name}.png")
    (figure,) = saved_figures
    _assert_png_of(path, figure, 130)
    rows = figure_rows(read_sweep(sweep_dir), name)
    assert len(rows) == 1  # the tiny sweep has one of each figure's W
    criteria, fitness = figure.axes
    heights = [bar.get_height() for bar in criteria.patches]
    assert heights == pytest.approx([rows[0][key] for key in ("F_l", "F_b", "F_e", "F_c")])
    own, paper = [bar.get_height() for bar in fitness.patches]
    best = json.loads((sweep_dir / f"w_{'-'.join(f'{w:g}' for w in rows[0]['weights'])}" / "best.json").read_text())
    assert own == pytest.approx(best["fitness"]["F_t"]) and paper == pytest.approx(rows[0]["F_t_paper"])


@pytest.fixture(scope="module")
def fall_then_walk(tmp_path_factory):
    """A learn folder whose start (p0) falls within its 2 s episodes (at 1.56 s) and whose best does not."""
    from biped.experiments.learn import learn_in_folder

    out = tmp_path_factory.mktemp("fig6") / "run"
    learn_in_folder(out, LearnConfig(max_evals=8, executor="serial"), sim=SimConfig(episode=EpisodeConfig(duration=2.0)),
                    render=False)
    return out


def test_fig6_draws_the_start_falling_and_the_best_walking(tmp_path, fall_then_walk, saved_figures):
    run = fall_then_walk
    best = json.loads((run / "best.json").read_text())
    assert best["start"]["summary"]["fell"] and not best["summary"]["fell"]
    path = make_figure("fig6", source=run, out=tmp_path / "fig6.png")
    (figure,) = saved_figures
    _assert_png_of(path, figure, 150)  # before_after_filmstrip's dpi
    before, after = figure.axes
    for ax, record in ((before, best["start"]), (after, best)):
        times = [float(t.get_text().split()[0]) for t in ax.texts if t.get_text().endswith(("s", "fell"))]
        assert len(times) >= 2 and np.all(np.diff(times) > 0)  # frames along the walk, in time order
        summary = record["summary"]
        # the last frame is the fall, or the episode's last tick (3 ms before T_b = T)
        assert times[-1] == pytest.approx(summary["balance_time_s"], abs=0.004)
        assert ax.texts[-1].get_text().endswith("fell") == summary["fell"]
        assert len(ax.get_lines()) >= 2 * len(times)  # two legs per frame
