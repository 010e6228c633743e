"""Files an experiment leaves behind: trajectories, summaries, filmstrips, animations."""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import Any, Iterable, Sequence

from biped.outputs import atomic_open, write_text
from biped.robot.spec import RobotSpec
from biped.sim.trajectory import Trajectory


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
