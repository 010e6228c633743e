"""``biped figure``: the paper's Figs. 3 to 6, regenerated from saved results.

=======  ==================  ==============================================
figure   drawn from          what it shows
=======  ==================  ==============================================
fig3     nothing             the Powell method on test functions
fig4     a sweep folder      the criteria of the best result per W (Fig. 4's W)
fig5     a sweep folder      the same for Fig. 5's W (w_l = 3)
fig6     a learn folder      the robot before (a) and after (b) learning
=======  ==================  ==============================================

Each figure is one entry of :data:`FIGURES`; :func:`make_figure` draws one
by name.  Nothing is learned again: fig4/fig5 read the runs' ``best.json``
files, fig6 re-simulates the run's start and best gains with the settings of
its ``config.toml`` (simulation is deterministic, so it is the run's walk).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Callable

from matplotlib.backends.backend_agg import FigureCanvasAgg

from biped.errors import BipedError
from biped.viz.study_plots import WEIGHT_FIGURE_TITLES, plot_weight_study

# --- the figures -------------------------------------------------------------


def _require_folder(source: str | Path | None, name: str, what: str) -> Path:
    if source is None:
        raise BipedError(f"{name} is drawn from {what}; give it with --from DIR")
    folder = Path(source)
    if not folder.is_dir():
        raise BipedError(f"folder {folder} does not exist; {name} needs {what}")
    return folder


def fig3(source: str | Path | None, out: str | Path | None) -> Path:
    """Fig. 3: Powell's line search and direction set, from nothing (default ``fig3.png``)."""
    from biped.viz.powell_figure import plot_fig3

    if source is not None:
        raise BipedError("fig3 is drawn from nothing; drop --from")
    return plot_fig3(Path(out) if out is not None else Path("fig3.png"))


def _weight_figure(name: str, source: str | Path | None, out: str | Path | None) -> Path:
    from biped.experiments.sweep import FIGURE_WEIGHTS, figure_rows, read_sweep, run_folder_name

    folder = _require_folder(source, name, "a sweep folder (biped sweep --out DIR)")
    if (folder / "best.json").is_file():
        raise BipedError(f"{folder} is one learning run, not a sweep folder; give the folder biped sweep --out wrote")
    rows = figure_rows(read_sweep(folder), name)
    if not rows:
        wanted = ", ".join(run_folder_name(w) for w in FIGURE_WEIGHTS[name])
        raise BipedError(f"{folder} holds none of {name}'s runs ({wanted}); run biped sweep --out {folder}")
    return plot_weight_study(rows, Path(out) if out is not None else folder / f"{name}.png", title=WEIGHT_FIGURE_TITLES[name])


def fig4(source: str | Path | None, out: str | Path | None) -> Path:
    """Fig. 4: the first priority among the criteria, from a sweep folder (default ``DIR/fig4.png``)."""
    return _weight_figure("fig4", source, out)


def fig5(source: str | Path | None, out: str | Path | None) -> Path:
    """Fig. 5: the second priority with w_l = 3, from a sweep folder (default ``DIR/fig5.png``)."""
    return _weight_figure("fig5", source, out)


def fig6(source: str | Path | None, out: str | Path | None) -> Path:
    """Fig. 6: the start gains falling and the best gains walking, from a learn folder (default ``DIR/fig6.png``)."""
    from biped.control.gains import Gains, load_gain_set
    from biped.experiments.config import SIM_TABLES, check_tables, read_toml, sim_config_from_mapping
    from biped.experiments.runfolder import CONFIG_NAME
    from biped.experiments.sweep import DEFAULT_WEIGHTS, read_best, run_folder_name
    from biped.sim.simulate import simulate
    from biped.viz.filmstrip import before_after_filmstrip

    folder = _require_folder(source, "fig6", "a learn folder (biped learn --out DIR)")
    config_path = folder / CONFIG_NAME
    if not (folder / "best.json").is_file() or not config_path.is_file():
        runs = [folder / run_folder_name(w) for w in DEFAULT_WEIGHTS if (folder / run_folder_name(w) / "best.json").is_file()]
        if runs:
            raise BipedError(f"{folder} is a sweep folder; give one of its runs, e.g. --from {runs[0]}")
        lacks = "best.json" if not (folder / "best.json").is_file() else CONFIG_NAME
        raise BipedError(f"{folder} holds no finished learning run (no {lacks}); run biped learn --out {folder}")
    best = read_best(folder)
    if "start" not in best or "gains" not in best["start"]:
        raise BipedError(f"{folder / 'best.json'} lacks the start gains ('start'); rerun biped learn --out {folder}")
    data = read_toml(config_path)
    check_tables(data, SIM_TABLES + ("fitness", "learn"), str(config_path))
    sim = sim_config_from_mapping(data, source=str(config_path))
    best_path = folder / "best.json"
    before = Gains.from_mapping(best["start"]["gains"], source=f"the start gains of {best_path}")
    after = Gains.from_mapping(best["gains"], source=f"the best gains of {best_path}")
    # the best's learned controller constants ([learn] variables) are in best.json, over the run's controller
    learned = load_gain_set(str(best_path)).settings.get("controller", {})
    after_sim = sim_config_from_mapping({**data, "controller": {**data.get("controller", {}), **learned}}, source=str(best_path))
    traj_before, traj_after = simulate(before, **sim.simulate_kwargs()), simulate(after, **after_sim.simulate_kwargs())
    path = Path(out) if out is not None else folder / "fig6.png"
    return before_after_filmstrip(traj_before, traj_after, path, spec=sim.robot)


@dataclasses.dataclass(frozen=True)
class FigureSpec:
    """One of the paper's figures: how to draw it, and from what."""

    draw: Callable[[str | Path | None, str | Path | None], Path]  # draw(source folder, out path) -> path
    source: str  # what --from names: "nothing", "a sweep folder", "a learn folder"
    caption: str  # the paper's caption


FIGURES: dict[str, FigureSpec] = {
    "fig3": FigureSpec(fig3, "nothing", "Illustration of optimization algorithm: a) Brent's 1-D optimization, b) Powell's directions"),
    "fig4": FigureSpec(fig4, "a sweep folder", "Criterion and fitness functions with different weight priorities"),
    "fig5": FigureSpec(fig5, "a sweep folder", "Optimization with w_l = 3 and w = 2 for other criterion functions"),
    "fig6": FigureSpec(fig6, "a learn folder", "Robot simulation (a) falling before optimization (b) walking after"),
}


def make_figure(name: str, *, source: str | Path | None = None, out: str | Path | None = None) -> Path:
    """Draws paper figure ``name`` (a key of :data:`FIGURES`) and returns the path written.

    Args:
      name: "fig3", "fig4", "fig5" or "fig6".
      source: the folder it is drawn from (none for fig3; see :data:`FIGURES`).
      out: the image to write; default ``fig3.png`` for fig3, else ``source/<name>.png``.

    Raises:
      BipedError: for an unknown name, or a missing or unfit folder.
    """
    if name not in FIGURES:
        raise BipedError(f"unknown figure {name!r}; choose one of {', '.join(FIGURES)}")
    if out is not None:
        _check_image_path(Path(out))
    try:
        return FIGURES[name].draw(source, out)
    except OSError as exc:
        raise BipedError(f"cannot write {name}: {exc.strerror or exc} ({exc.filename or out})") from None


def _check_image_path(path: Path) -> None:
    """Raises BipedError unless ``path`` can be written as an image file."""
    from biped.inputs import blocking_file, check_examinable

    check_examinable(path, "--out")
    if path.is_dir():
        raise BipedError(f"--out {path} is a folder; give an image file such as {path / 'figure.png'}")

    if (file := blocking_file(path)) is not None:  # refused before the figure is drawn, not after
        raise BipedError(f"--out {path} lies inside the file {file}, not a folder; give a path in a folder")
    formats = FigureCanvasAgg.get_supported_filetypes()
    suffix = path.suffix.lstrip(".").lower()
    if suffix not in formats:
        raise BipedError(f"--out {path} has no image suffix matplotlib can write; use one of .{', .'.join(sorted(formats))}")
