"""Playing a saved walk back in MuJoCo Studio: ``biped view --replay trajectory.npz``.

:class:`Replay` is a ``trajectory.npz`` written by ``biped walk --out DIR``,
checked (one line and exit 2 for a missing, corrupt or incomplete file).
:class:`ReplayPlayer` is the Studio simulation plugin that shows it: instead
of integrating the physics it writes the recorded ``qpos``/``qvel`` of each
control tick into the data Studio shows, at the wall-clock pace and the speed
picked in Studio.  What Studio's controls do to it:

* **Pause / Run**, **Speed**, **Step Fwd**: as live; Run at the last frame
  plays the walk again from the start.
* **Reset**: back to the first frame.
* **Scrubbing**: Studio's timeline (the slider under Step Back / Step Fwd,
  the Left and Right arrows while paused) is the recording itself, from its
  first tick to its last; the biped panel's time slider jumps anywhere too.
* **Mouse push**: nothing moves; a replay is a recording, not a simulation.
"""

from __future__ import annotations

import time
import zipfile
from pathlib import Path
from typing import Any, Callable

import mujoco
import numpy as np
from mujoco.studio import messages, sim, sim_history, step_control

from biped.errors import BipedError
from biped.sim.trajectory import QPOS_NAMES, Trajectory
from biped.viewer.messages import EpisodeStatus, SeekEvent
from biped.viewer.pacing import Pacer

_HOW_TO_WRITE = "write one with 'biped walk --out DIR' (DIR/trajectory.npz)"


class Replay:
    """The recorded states of a saved walk, one row per control tick.

    Attributes:
      time: (N,) s, strictly increasing.
      qpos, qvel: (N, 9), the generalised state (QPOS_NAMES order) at the start of each tick.
      summary, info: the walk's summary and what produced it.
      path: the file it came from.
    """

    def __init__(self, time: np.ndarray, qpos: np.ndarray, qvel: np.ndarray, *, summary: dict[str, Any],
                 info: dict[str, Any], support: np.ndarray | None = None, support_ankle_x: np.ndarray | None = None,
                 path: str = ""):  # fmt: skip
        self.time, self.qpos, self.qvel = time, qpos, qvel
        self.summary, self.info, self.path = summary, info, path
        n = len(time)
        self._steps = None if support is None or support.shape != (n,) else np.concatenate([[0], np.cumsum(np.diff(support) != 0)])
        self._ankle_x = None if support_ankle_x is None or support_ankle_x.shape != (n,) else support_ankle_x

    def steps_until(self, frame: int) -> int:
        """Support exchanges from the start up to row ``frame`` (0 if the file does not say)."""
        return 0 if self._steps is None else int(self._steps[frame])

    def distance_until(self, frame: int) -> float:
        """m, the support ankle's forward distance at row ``frame`` (0 if the file does not say)."""
        return 0.0 if self._ankle_x is None else float(self._ankle_x[frame])

    @classmethod
    def load(cls, path: str | Path) -> "Replay":
        """Reads and checks a ``trajectory.npz``.

        Raises:
          BipedError: if the file is missing, not a trajectory, or lacks the
            full record (``qpos``, ``qvel``) or has NaNs in it.
        """
        from biped.inputs import blocking_file, check_examinable

        path = check_examinable(path, "replay file")
        if not path.is_file():

            file = blocking_file(path)
            what = ("is a folder" if path.is_dir() else "does not exist" if file is None
                    else f"lies inside the file {file}, not a folder")  # fmt: skip
            raise BipedError(f"replay file {str(path)!r} {what}; {_HOW_TO_WRITE}")
        try:
            # the reader of run files: bounded, every array header checked before allocating, no link out of its folder
            traj = Trajectory.load(path, within=path.parent)
        except BipedError as exc:
            raise BipedError(f"replay file {str(path)!r}: {exc}; {_HOW_TO_WRITE}") from None
        except (OSError, ValueError, KeyError, EOFError, TypeError, zipfile.BadZipFile) as exc:
            reason = " ".join(str(exc).split()) or type(exc).__name__
            raise BipedError(f"replay file {str(path)!r} is not a readable trajectory ({reason[:120]}); {_HOW_TO_WRITE}") from None
        _check_record(traj, str(path))
        if traj.qpos is None or traj.qvel is None:
            raise BipedError(
                f"replay file {str(path)!r} has no qpos/qvel (it was recorded with record='fitness'); {_HOW_TO_WRITE}"
            )
        n = traj.time.shape[0] if traj.time.ndim == 1 else -1
        width = len(QPOS_NAMES)
        for name, array in (("qpos", traj.qpos), ("qvel", traj.qvel)):
            if array.shape != (n, width):
                raise BipedError(
                    f"replay file {str(path)!r}: {name} has shape {array.shape}, expected ({n}, {width}) "
                    f"(one row of {', '.join(QPOS_NAMES)} per time); {_HOW_TO_WRITE}"
                )
        if n < 1:
            raise BipedError(f"replay file {str(path)!r} holds no ticks; {_HOW_TO_WRITE}")
        arrays = (traj.time, traj.qpos, traj.qvel)
        if not all(np.issubdtype(a.dtype, np.floating) and np.isfinite(a).all() for a in arrays):
            raise BipedError(f"replay file {str(path)!r} has non-finite or non-numeric values; {_HOW_TO_WRITE}")
        if n > 1 and not (np.diff(traj.time) > 0).all():
            raise BipedError(f"replay file {str(path)!r}: its time column is not increasing; {_HOW_TO_WRITE}")
        return cls(
            traj.time, traj.qpos, traj.qvel, summary=traj.summary, info=traj.info, support=traj.support,
            support_ankle_x=traj.support_ankle_x, path=str(path),
        )  # fmt: skip

    @property
    def slope_deg(self) -> float:
        """The ground slope the walk was simulated on, degrees (checked by :meth:`load`)."""
        return float(self.info.get("slope_deg") or 0.0)

    @property
    def terrain(self):
        """The ground the walk was simulated on (a :class:`~biped.sim.terrain.Terrain`), None for the plane
        (and for a record from before terrain existed; checked by :meth:`load`)."""
        from biped.sim.terrain import Terrain

        terrain = self.info.get("terrain")
        return None if terrain is None else Terrain.from_mapping(terrain, source="the replay's info")

    @property
    def period(self) -> float:
        """s, the control period between two rows (checked by :meth:`load`)."""
        period = self.info.get("control_period_s")
        if period:
            return float(period)
        return float(np.median(np.diff(self.time))) if len(self.time) > 1 else 0.003

    def __len__(self) -> int:
        return len(self.time)

    def frame_at(self, t: float) -> int:
        """The row shown at time ``t`` s: the last one that starts at or before it."""
        return int(np.clip(np.searchsorted(self.time, t, side="right") - 1, 0, len(self.time) - 1))


def _check_record(traj: Trajectory, path: str) -> None:
    """The types and ranges of what a replay reads besides the state: its info, summary and step columns.

    Raises:
      BipedError: naming the first value of the wrong type or out of range.
    """
    from biped.control.config import MAX_CONTROL_PERIOD
    from biped.errors import check_finite_number
    from biped.sim.runtime import check_slope

    def bad(what: str) -> BipedError:
        return BipedError(f"replay file {path!r}: {what}; {_HOW_TO_WRITE}")

    for name, value in (("info", traj.info), ("summary", traj.summary)):
        if not isinstance(value, dict):
            raise bad(f"its {name} is a JSON {type(value).__name__}, not an object")
    info, summary = traj.info, traj.summary
    try:
        if info.get("slope_deg") is not None:
            check_slope(info["slope_deg"], "its info's slope_deg")
        if info.get("terrain") is not None:
            from biped.sim.terrain import Terrain

            if not isinstance(info["terrain"], dict):
                raise BipedError(f"its info's terrain must be an object, got {type(info['terrain']).__name__}")
            Terrain.from_mapping(info["terrain"], source="its info's terrain")
        period = info.get("control_period_s")
        if period is not None:
            period = check_finite_number(period, "its info's control_period_s")
            if not 0 < period <= MAX_CONTROL_PERIOD:
                raise BipedError(f"its info's control_period_s must be in (0, {MAX_CONTROL_PERIOD:g}] s, got {period:g}")
        if "balance_time_s" in summary:
            check_finite_number(summary["balance_time_s"], "its summary's balance_time_s")
    except BipedError as exc:
        raise bad(str(exc)) from None
    if not isinstance(summary.get("fell", False), bool):
        raise bad(f"its summary's fell is {summary['fell']!r}, not true or false")
    if not isinstance(summary.get("fall_reason"), (str, type(None))):
        raise bad("its summary's fall_reason is not text")
    for name in ("support", "support_ankle_x"):
        column = getattr(traj, name)
        if column is not None and not (np.issubdtype(column.dtype, np.number) and np.isfinite(column).all()):
            raise bad(f"its {name} column has non-finite or non-numeric values")


class ReplayPlayer(step_control.StepControl):
    """Studio's stepper, showing a recorded walk row by row instead of integrating.

    Args:
      replay: the walk.
      model, data: what Studio shows (the robot built from the same RobotSpec).
      clock: the wall clock in seconds (tests pass a fake one).

    Raises:
      BipedError: if the trajectory's columns do not fit the model.
    """

    def __init__(self, replay: Replay, model: mujoco.MjModel, data: mujoco.MjData, *,
                 clock: Callable[[], float] = time.monotonic):  # fmt: skip
        super().__init__()
        if model.nq != replay.qpos.shape[1] or model.nv != replay.qvel.shape[1]:
            raise BipedError(f"replay file {replay.path!r} does not fit the robot model (nq {model.nq}, nv {model.nv})")
        self.replay, self.model, self.data = replay, model, data
        self.pacer = Pacer(replay.period, clock=clock)
        self._sent: dict[type, object] = {}  # the last status and history sent to the viewer
        self.frame = 0
        self.show(0)

    def show(self, frame: int) -> None:
        """Writes row ``frame`` into the data (and runs the kinematics for it)."""
        self.frame = int(np.clip(frame, 0, len(self.replay) - 1))
        self.data.time = self.replay.time[self.frame]
        self.data.qpos[:] = self.replay.qpos[self.frame]
        self.data.qvel[:] = self.replay.qvel[self.frame]
        mujoco.mj_forward(self.model, self.data)
        self._shown_time = float(self.data.time)

    @property
    def at_end(self) -> bool:
        return self.frame == len(self.replay) - 1

    @messages.handler(priority=messages.Priority.INTERNAL)
    def _on_step(self, event: messages.StepEvent) -> None:
        if event.data is not self.data:
            return
        with self._send_if_changes():
            self._advance()
        self._publish()
        time.sleep(0.001)  # yield to the viewer thread, as StepControl does

    def _publish(self) -> None:
        """Sends the status and the history to the viewer when they differ from what it was sent last."""
        for message in (self.status(), self.history()):
            if self._sent.get(type(message)) != message:
                self._sent[type(message)] = message
                self.handle.send_to_viewer(message)

    # --- Studio's timeline is the recording's ---------------------------------------
    def history(self) -> sim_history.SimHistorySnapshot:
        """The whole recording as Studio's history: frame 0 the oldest, the last frame its head (index 0)."""
        last = len(self.replay) - 1
        return sim_history.SimHistorySnapshot(
            size=len(self.replay), index=self.frame - last,
            head_time=float(self.replay.time[-1]), tail_time=float(self.replay.time[0]),
        )  # fmt: skip

    @messages.handler(priority=messages.Priority.INTERNAL)
    def _on_scrub(self, snapshot: sim_history.SimHistorySnapshot) -> bool:
        """Studio's timeline slider, Step Back and the arrow keys: show that frame, paused."""
        self.pacer.restart()
        self.show(len(self.replay) - 1 + snapshot.index)
        self.handle.dispatch(messages.RequestPauseEvent(pause_state=sim.PauseState.NORMAL_PAUSED))
        self._publish()
        return True

    def _advance(self) -> None:
        control = self.step_control
        if float(self.data.time) != self._shown_time:  # Studio changed the state (a State panel edit)
            self.pacer.restart()
            self.show(self.replay.frame_at(float(self.data.time)))
        if control.get_pause_state() != sim.PauseState.UNPAUSED:
            self.pacer.restart()
            if control.consume_single_step_request():
                self.show(self.frame + 1)
            return
        if self.at_end:  # Run at the end plays it again
            self.pacer.restart()
            self.show(0)
            return
        n = self.pacer.due(float(self.data.time), control.get_speed())
        if n:
            self.show(self.frame + n)
        self.pacer.advanced(float(self.data.time))
        if self.at_end:
            self.handle.dispatch(messages.RequestPauseEvent(pause_state=sim.PauseState.NORMAL_PAUSED))

    def _snapshot(self) -> messages.StepControlSnapshot:
        """Studio's step-control snapshot, with the speed this player achieves."""
        return messages.StepControlSnapshot.from_step_control(self.step_control, speed_measured=self.pacer.measured)

    def status(self) -> EpisodeStatus:
        """What the biped panel shows: the walk so far, up to the frame shown."""
        replay, frame = self.replay, self.frame
        summary = replay.summary
        fall_time = float(summary["balance_time_s"]) if summary.get("fell") and "balance_time_s" in summary else None
        shown = fall_time is not None and float(self.data.time) >= fall_time
        return EpisodeStatus(
            mode="replay",
            source=Path(replay.path).name,
            time=round(float(self.data.time), 2),
            steps=replay.steps_until(frame),
            distance=round(replay.distance_until(frame), 3),
            fall_time=fall_time if shown else None,
            fall_reason=summary.get("fall_reason") if shown else None,
            end_time=float(replay.time[-1]),
            speed=round(self.pacer.measured),
        )

    @messages.handler
    def _on_seek(self, event: SeekEvent) -> bool:
        self.pacer.restart()
        self.show(self.replay.frame_at(event.time))
        self._publish()
        return True

    @messages.handler(priority=messages.Priority.INTERNAL - 1)  # after ViewerHandle's, which zeroes the data
    def _on_reset(self, _: messages.ResetEvent) -> None:
        self.pacer.restart()
        self.show(0)
        self._publish()

    @messages.handler
    def _announce(self, _: messages.PostModelEvent) -> None:
        self._sent.clear()  # a new model on the viewer: tell it everything again
        self._publish()

    @messages.handler
    def _on_load_model(self, event: messages.LoadModelEvent) -> bool:
        """Reload goes back to the start; a model dropped on the page is not loaded."""
        if not event.path:
            self.handle.dispatch(messages.ResetEvent())
        return True
