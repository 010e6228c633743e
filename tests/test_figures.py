import pytest

from _cli import assert_one_line_error, run_cli
from biped.errors import BipedError
from biped.experiments.figures import FIGURES, make_figure
from biped.experiments.learn import LearnConfig
from biped.experiments.sweep import run_sweep
from biped.sim.config import EpisodeConfig, SimConfig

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


def test_fig3_from_nothing(tmp_path):
    proc = run_cli("figure", "fig3", "--out", tmp_path / "f3.png")
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "f3.png").read_bytes()[:8] == PNG


@pytest.mark.parametrize("name", ["fig4", "fig5"])
def test_weight_figures_from_a_sweep_folder(tmp_path, sweep_dir, name):
    proc = run_cli("figure", name, "--from", sweep_dir, "--out", tmp_path / f"{name}.png")
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / f"{name}.png").read_bytes()[:8] == PNG


def test_fig6_from_a_learn_folder_defaults_into_it(sweep_dir):
    run = sweep_dir / "w_3-2-1-1"
    proc = run_cli("figure", "fig6", "--from", run)
    assert proc.returncode == 0, proc.stderr
    assert (run / "fig6.png").read_bytes()[:8] == PNG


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
def test_bad_figure_arguments_are_one_line_errors(tmp_path, sweep_dir, args, fragment):
    args = [a.format(tmp=tmp_path, sweep=sweep_dir) for a in args]
    assert_one_line_error(run_cli("figure", *args), fragment)


def test_a_corrupt_best_json_is_named(tmp_path):
    run = tmp_path / "sweep" / "w_1-1-1-1"
    run.mkdir(parents=True)
    (run / "best.json").write_text("{not json")
    assert_one_line_error(run_cli("figure", "fig4", "--from", tmp_path / "sweep"), "cannot read")
