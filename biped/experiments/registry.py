"""The shipped experiments, by name: ``biped learn --experiment NAME``.

An experiment is a named config file (the tables of
:class:`biped.experiments.config.ExperimentConfig`) that ships with the
package, so a result in the README can be reproduced by name.  ``paper`` is
the defaults themselves: section V of the paper.
"""

from __future__ import annotations

import dataclasses
from importlib import resources

from biped.errors import BipedError
from biped.experiments.config import ExperimentConfig


@dataclasses.dataclass(frozen=True)
class Experiment:
    """One shipped experiment.

    Attributes:
      name: what ``--experiment`` takes.
      summary: one line for ``--help`` and the README.
      filename: its TOML file in ``biped/experiments/`` (None: the defaults).
    """

    name: str
    summary: str
    filename: str | None = None

    def path(self) -> str | None:
        """The config file's path (None for the defaults)."""
        if self.filename is None:
            return None
        return str(resources.files("biped") / "experiments" / self.filename)

    def config(self) -> ExperimentConfig:
        """The experiment's settings."""
        return ExperimentConfig.load(self.path())


EXPERIMENTS: dict[str, Experiment] = {
    e.name: e
    for e in (
        Experiment("paper", "section V of the paper: p0, W = [3 2 1 1], the paper's Powell (the defaults)"),
        Experiment("limit-cycle", "a 20 s walk scored with flat foot and periodicity, under pushes, slopes and mass",
                   "limit-cycle.toml"),
        Experiment("robust", "the shipped robust gait, the same run as robust-hold (issue 17): robust-floor-start "
                   "re-learned with the loading ankle and the knee hold against early pushes, floor steps, starts "
                   "of 0.3-1.2 m/s, slopes, masses and friction", "robust.toml"),
        Experiment("robust-v1", "robust as it shipped before issue 17: an efficient gait at 0.65 m/s learned from "
                   "sturdy-v1 against pushes, slopes, starts, masses and friction; its torso leans 0.7 rad",
                   "robust-v1.toml"),
        Experiment("upright-a", "stage A of robust (issue 17): an upright torso (torso integral over the walk, F_u), "
                   "from upright-start", "upright-a.toml"),
        Experiment("upright", "stage B (issue 17): upright-a learned against pushes of +-3.5 and +-5 N s, slopes and "
                   "starts at 0.3 and 1.2 m/s; torso 0.23 rad from upright", "upright.toml"),
        Experiment("upright-c", "stage C (issue 17): upright learned against pushes of +-2 and +-3 N s early in the step "
                   "(phases 0.05, 0.2, 0.35) and at 0.7, with the torso damping learned", "upright-c.toml"),
        Experiment("upright-d", "stage D (issue 17): upright-c learned against pushes of +-1.5 and +-2.5 N s at phases "
                   "0 to 0.375 of the step and at 0.7", "upright-d.toml"),
        Experiment("upright-e", "stage E (issue 17, target 1): upright-e-start (upright-d with theta_sp3 0.05 and a start "
                   "phase leaning the torso forward) learned on upright-d's training set with the upright term weighted 3",
                   "upright-e.toml"),
        Experiment("upright-f", "stage F (issue 17): upright-e learned with pushes of +-0.5 N s added to upright-e's "
                   "and floor steps of -3 and +1.5 cm", "upright-f.toml"),
        Experiment("robust-retract", "robust-v1 re-learned with swing-leg retraction on (2 rad/s) and floor steps of "
                   "-3 and +2 cm in its training set; not shipped as a gain set (docs/explanation/retraction.md)",
                   "robust-retract.toml"),
        Experiment("robust-floor", "robust-v1 re-learned with swing-leg retraction on (2 rad/s), floor steps of -3 "
                   "and +1.5 cm in its training set and speed and cost weighted up (issue 17)", "robust-floor.toml"),
        Experiment("robust-start", "robust-v1 with the start phase on ([controller] start_phase) re-learned on starts "
                   "at 0.3, 0.5, 0.95, 1.0 and 1.2 m/s (issue 17, target 4)", "robust-start.toml"),
        Experiment("robust-floor-start", "robust-floor with the start phase on, its constants fitted for robust-floor, "
                   "re-learned on starts at 0.3, 0.5, 0.95, 1.0 and 1.2 m/s (issue 17, targets 4 and 5)",
                   "robust-floor-start.toml"),
        Experiment("robust-hold", "robust-floor-start re-learned with the loading ankle and the knee hold on against "
                   "backward pushes of -3.5 and -4 N s early in the step (issue 17, target 3)", "robust-hold.toml"),
        Experiment("robust-eco", "robust re-learned for a cheaper walk (cost of transport <= 0.30 at >= 0.65 m/s) with "
                   "the swing-foot clearance and a tighter ankle bound, on robust's training set (issue 17, target 2 "
                   "with targets 4 and 5)", "robust-eco.toml"),
        Experiment("sturdy", "the most push-tolerant geared gait: robust-v1's training set, cost of transport weighted 0.4 "
                   "(from sturdy-v1)", "sturdy.toml"),
        Experiment("efficient", "the cheapest geared gait: cost of transport weighted 2, pushes of +-1.5 N s at step "
                   "phases (from efficient-v1)", "efficient.toml"),
        Experiment("fast", "a geared gait towards 1.1 m/s, pushes of +-1.5 N s at step phases (from fast-v1)",
                   "fast.toml"),
        Experiment("cruise", "walks at a commanded speed: a gain schedule over efficient, sturdy and fast whose "
                   "fastest anchor is learned at 0.8-0.9 m/s commands (from cruise-start)", "cruise.toml"),
    )
}  # fmt: skip


def experiment(name: str) -> Experiment:
    """The shipped experiment ``name``, or a BipedError listing them."""
    if name not in EXPERIMENTS:
        raise BipedError(f"unknown experiment {name!r}; choose one of {', '.join(EXPERIMENTS)}")
    return EXPERIMENTS[name]
