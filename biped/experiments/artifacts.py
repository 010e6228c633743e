"""Files an experiment leaves behind: trajectories, summaries, filmstrips, animations."""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import Any, Iterable, Sequence

from biped.outputs import atomic_open, biped_version, write_text
from biped.robot.spec import RobotSpec
from biped.sim.trajectory import Trajectory

#: The file ``biped walk``, ``analyze`` and ``robustness`` write beside their results with ``--out``: what
#: was walked (:func:`inputs_document`).
INPUTS_NAME = "inputs.json"


def write_json(path: Path, obj) -> None:
    """Writes ``obj`` as indented JSON atomically (:func:`biped.outputs.atomic_open`: never through a link)."""
    text = json.dumps(obj, indent=2, allow_nan=False) + "\n"  # a value that is not JSON fails before the file is touched
    write_text(path, text)


def write_csv_rows(path: Path, header: Sequence[str], rows: Iterable[Sequence[Any]]) -> Path:
    """Writes a CSV table atomically (:func:`biped.outputs.atomic_open`); None cells are left empty."""
    with atomic_open(path, "w", newline="") as stream:
        writer = csv.writer(stream)
        writer.writerow(header)
        for row in rows:
            writer.writerow(["" if cell is None else cell for cell in row])
    return path


def write_walk(traj: Trajectory, out: Path, *, spec: RobotSpec | None = None, gif: bool = True, stem: str = "") -> None:
    """Writes ``trajectory.npz``, ``summary.json``, ``filmstrip.png`` and ``walk.gif`` into ``out``.

    Args:
      traj: a full trajectory.
      out: an existing folder.
      spec: the robot it was simulated with.
      gif: also write the animation (the slowest part, a few seconds).
      stem: prefix for the file names (``"before_"``...).
    """
    from biped.viz.animation import animate
    from biped.viz.filmstrip import filmstrip

    traj.save(out / f"{stem}trajectory.npz")
    write_json(out / f"{stem}summary.json", traj.summary)
    filmstrip(traj, out / f"{stem}filmstrip.png", spec=spec)
    if gif:
        animate(traj, out / f"{stem}walk.gif", spec=spec)


def inputs_document(*, command: str, gains, gains_source: str, sim) -> dict[str, Any]:
    """What a command's results were walked with, as the JSON object :data:`INPUTS_NAME` holds.

    It is a gain file (:func:`biped.control.gains.load_gain_set` reads its ``gains``, ``robot``,
    ``controller`` and ``initial`` entries): the 13 gains and every robot, controller and initial
    setting as simulated, the gain set's own with a config's and the command's options over them.
    ``biped walk --gains DIR/inputs.json`` therefore walks the same robot under the same controller
    from the same start with no config. Beside them, for the record: the command as typed, where the
    gains came from, the episode and terrain tables, and the biped and MuJoCo versions.

    Args:
      command: the command line (``biped walk --gains robust ...``).
      gains: the :class:`biped.control.gains.Gains` walked.
      gains_source: the ``--gains`` value it was loaded from.
      sim: the :class:`biped.sim.config.SimConfig` walked.
    """
    import datetime

    import mujoco

    tables = sim.to_dict()
    return {
        "command": command,
        "gains_source": gains_source,
        "gains": gains.to_dict(),
        **{name: tables[name] for name in ("robot", "controller", "initial", "episode")},
        **({"terrain": tables["terrain"]} if "terrain" in tables else {}),
        "biped_version": biped_version(),
        "mujoco_version": mujoco.__version__,
        "written_utc": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
    }


def write_inputs(out: Path, **document: Any) -> Path:
    """Writes :func:`inputs_document` (its keywords) as ``out/inputs.json``."""
    path = Path(out) / INPUTS_NAME
    write_json(path, inputs_document(**document))
    return path
