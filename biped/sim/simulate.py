"""The simulation loop: control every Ts, physics sub-steps, push, slope, divergence.

One call of :func:`simulate` is one episode: build (or reuse) the MuJoCo
model, put the robot in its initial condition, then every control period read
the measurement, let the controller pick torques, and advance the physics by
``Ts / timestep`` steps with the torques held.  The episode ends at
``duration`` or when the controller's Robot Falling event fires.  A diverging
simulation (MuJoCo's NaN/instability warnings) ends as a fall with
``fall_reason == "diverged"``, never as an exception.
"""

from __future__ import annotations

import contextlib
import math
from typing import Iterator, Sequence

import mujoco
import numpy as np

from biped.control.config import ControllerConfig
from biped.control.controller import Controller
from biped.control.fsm import FsmState, Phase
from biped.control.gains import Gains, load_gains
from biped.errors import BipedError, check_finite_number
from biped.robot.mjcf import build_model
from biped.robot.physics import Physics
from biped.robot.spec import RobotSpec
from biped.sim.initial import InitialCondition, apply_initial_condition
from biped.sim.state import SimState
from biped.sim.trajectory import Trajectory

RECORD_MODES = ("full", "fitness")
# Columns of the per-tick fitness record (see the loop in simulate).
_F_COLUMNS = 20
_F_ANGLES = slice(5, 9)  # hip_r, ankle_r, hip_l, ankle_l
_F_TORQUES = slice(9, 13)
_F_KNEES = slice(13, 15)
_F_FORCES = slice(15, 19)  # heel_r, toe_r, heel_l, toe_l
_F_SATURATED = 19
# MuJoCo's soft joint stops let a joint press this far into its stop (rad);
# a joint counts as out of range only past its range by more than this.
RANGE_TOLERANCE = 0.02
_BAD_STATE_WARNINGS = (
    mujoco.mjtWarning.mjWARN_BADQPOS,
    mujoco.mjtWarning.mjWARN_BADQVEL,
    mujoco.mjtWarning.mjWARN_BADQACC,
    mujoco.mjtWarning.mjWARN_BADCTRL,  # MuJoCo zeroes such a control and goes on
)


@contextlib.contextmanager
def _captured_mujoco_warnings() -> Iterator[list[str]]:
    """Collects MuJoCo's warnings instead of letting it print them to stderr."""
    messages: list[str] = []
    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(messages.append)
    try:
        yield messages
    finally:
        mujoco.set_mju_user_warning(previous)


def _check_push(push) -> tuple[float, float] | None:
    if push is None:
        return None
    if isinstance(push, str) or not isinstance(push, Sequence) or len(push) != 2:
        raise BipedError(f"push must be (time in s, impulse in N s), got {push!r}")
    t = check_finite_number(push[0], "push time")
    impulse = check_finite_number(push[1], "push impulse")
    if t < 0:
        raise BipedError(f"push time must be >= 0 s, got {t}")
    return t, impulse


def gait_quality(fit: np.ndarray, spec: RobotSpec, config: ControllerConfig) -> dict[str, object]:
    """The summary's gait-quality entries from the per-tick record.

    * ``foot_flat_fraction``: fraction of ticks (each tick has a support foot,
      so: of stance) with both heel and toe of the support foot touching;
    * ``saturated_fraction``: fraction of ticks in which a torque was clipped
      (a motor at its limit, or the support ankle at its tipping bounds);
    * ``joints_out_of_range``: the joints that left their range
      (RobotSpec.hip_range, ankle_range, knee 0..knee_max_flexion) by more
      than RANGE_TOLERANCE, as names like ``"ankle_left"``.
    """
    if fit.shape[0] == 0:
        return {"foot_flat_fraction": 0.0, "saturated_fraction": 0.0, "joints_out_of_range": []}
    left_supports = fit[:, 4] == 1
    forces = fit[:, _F_FORCES]
    heel = np.where(left_supports, forces[:, 2], forces[:, 0])
    toe = np.where(left_supports, forces[:, 3], forces[:, 1])
    threshold = config.contact_threshold
    flat = (heel > threshold) & (toe > threshold)
    columns = {
        "hip_right": (fit[:, 5], spec.hip_range),
        "ankle_right": (fit[:, 6], spec.ankle_range),
        "hip_left": (fit[:, 7], spec.hip_range),
        "ankle_left": (fit[:, 8], spec.ankle_range),
        "knee_right": (fit[:, 13], (0.0, spec.knee_max_flexion)),
        "knee_left": (fit[:, 14], (0.0, spec.knee_max_flexion)),
    }
    out = [
        name
        for name, (angle, (low, high)) in columns.items()
        if angle.min() < low - RANGE_TOLERANCE or angle.max() > high + RANGE_TOLERANCE
    ]
    return {
        "foot_flat_fraction": float(flat.mean()),
        "saturated_fraction": float(fit[:, _F_SATURATED].mean()),
        "joints_out_of_range": out,
    }


def simulate(
    gains: Gains | str,
    *,
    duration: float = 5.5,
    spec: RobotSpec | None = None,
    push: tuple[float, float] | None = None,
    slope_deg: float = 0.0,
    controller: ControllerConfig | None = None,
    initial: InitialCondition | None = None,
    record: str = "full",
    start: SimState | None = None,
    stop_after_steps: int | None = None,
) -> Trajectory:
    """Simulates one walking episode.

    Args:
      gains: the controller's parameters, or a name/path for :func:`load_gains`.
      duration: simulated time T_e in s (the paper's is 5.5).
      spec: the robot (default ``RobotSpec()``).
      push: optional ``(time_s, impulse_Ns)``, a push on the torso COM along
        the ground, positive forward, applied as a constant force over the
        one control period that contains ``time_s``.
      slope_deg: ground slope in degrees, positive uphill (gravity is tilted).
      controller: the controller's fixed constants (default ``ControllerConfig()``).
      initial: the initial condition (default ``InitialCondition()``).
      record: ``"full"`` keeps every time series; ``"fitness"`` only those the
        fitness needs (faster).
      start: continue from this state (taken from an earlier trajectory's
        ``exchange_states`` or ``final_state``) instead of the initial
        condition; ``duration`` is then counted from ``start.time``.
      stop_after_steps: end the episode (without a fall) at the first tick
        after this many support exchanges; its last ``exchange_states``
        entry is then the ``final_state``.

    Returns:
      The :class:`Trajectory`, with its ``summary``.

    Raises:
      BipedError: on bad arguments (never for a falling or diverging robot).
    """
    gains = load_gains(gains)
    spec = spec or RobotSpec()
    config = controller or ControllerConfig()
    initial = initial or InitialCondition()
    duration = check_finite_number(duration, "duration")
    if duration <= 0:
        raise BipedError(f"duration must be > 0 s, got {duration}")
    slope_deg = check_finite_number(slope_deg, "slope")
    if abs(slope_deg) >= 30:
        raise BipedError(f"slope must be within +-30 degrees, got {slope_deg}")
    push = _check_push(push)
    if record not in RECORD_MODES:
        raise BipedError(f"record must be one of {', '.join(RECORD_MODES)}, got {record!r}")
    substeps = round(config.control_period / spec.timestep)
    if substeps < 1 or abs(substeps * spec.timestep - config.control_period) > 1e-9:
        raise BipedError(
            f"the control period ({config.control_period} s) must be a whole number of physics "
            f"timesteps ({spec.timestep} s)"
        )

    model = build_model(spec)
    slope = math.radians(slope_deg)
    # Uphill: gravity gains a backward component along the ground.
    model.opt.gravity[:] = (-spec.gravity * math.sin(slope), 0.0, -spec.gravity * math.cos(slope))
    data = mujoco.MjData(model)
    physics = Physics(model, data, spec, slope)
    ctrl = Controller(gains, config=config, spec=spec)
    if start is None:
        apply_initial_condition(physics, initial, spec)
        mujoco.mj_forward(model, data)
        ctrl.reset(FsmState(support=initial.support, phase=Phase.BALANCE))
    else:
        start.apply(model, data)
        ctrl.restore(start.controller)
    if stop_after_steps is not None and (isinstance(stop_after_steps, bool) or not isinstance(stop_after_steps, int) or stop_after_steps < 1):
        raise BipedError(f"stop_after_steps must be an integer >= 1, got {stop_after_steps!r}")
    t0 = float(data.time)
    origin = physics.measure()
    x0 = origin.leg_state(ctrl.state.support).ankle_x  # distance is counted from the support ankle at the start
    exchange_states: list[SimState] = []
    steps_seen = steps_at_start = ctrl.state.steps
    exchanged = False

    period = config.control_period
    n_ticks = max(1, round(duration / period))
    push_tick = None if push is None else int((push[0] - t0) // period)  # push time is on the episode's clock
    push_force = 0.0 if push is None else push[1] / period
    torso_id = model.body("torso").id
    full = record == "full"
    half_step = 0.5 * spec.timestep
    rows: list[tuple] = []  # the full record, one row per tick
    # What the fitness, eq. (9) and the gait-quality summary need, one row per
    # tick (columns _F_*): time, torso pitch, both thighs, support leg, the four
    # motor joint angles, the four torques, both knees, the four contact
    # forces, and whether a torque was clipped.
    fit_rows: list[tuple] = []

    # Local names for the per-tick calls (this loop is the whole cost of an evaluation).
    measure, control, step, append = physics.measure, ctrl.step, mujoco.mj_step, fit_rows.append
    ctrl_array, fallen = data.ctrl, Phase.FALLEN
    with _captured_mujoco_warnings() as warnings:
        previous = None
        fall_reason = None
        for tick in range(n_ticks + 1):
            m = measure()
            # MuJoCo resets the data (time back to 0) when the state turns bad.
            if m.time < t0 + tick * period - half_step or not math.isfinite(m.com_z):
                fall_reason = "diverged"
                m = previous or m  # the episode ends at the last sound state
                break
            if exchanged:  # the Poincaré section: the first tick after a support exchange
                exchanged = False
                exchange_states.append(SimState.capture(data, ctrl.snapshot()))
                if stop_after_steps is not None and steps_seen - steps_at_start >= stop_after_steps:
                    break
            if tick == n_ticks:
                break
            torques = control(m)
            state = ctrl.state
            right, left = m.right, m.left
            append(
                (
                    m.time, m.torso_pitch, right.thigh, left.thigh, 0 if state.support == "right" else 1,
                    right.hip, right.ankle, left.hip, left.ankle, *torques, right.knee, left.knee,
                    right.heel_force, right.toe_force, left.heel_force, left.toe_force, ctrl.saturated,
                )
            )  # fmt: skip
            if full:
                rows.append(
                    (
                        *data.qpos.tolist(),
                        *data.qvel.tolist(),
                        *torques,
                        right.heel_force,
                        right.toe_force,
                        left.heel_force,
                        left.toe_force,
                        *ctrl.filtered_force.values(),
                        int(state.leg_mode("right")),
                        int(state.leg_mode("left")),
                        m.com_x,
                        m.com_z,
                        m.leg_state(state.support).ankle_x,
                    )
                )
            if state.steps != steps_seen:
                steps_seen, exchanged = state.steps, True
            if state.phase == fallen:
                fall_reason = "left the ground" if ctrl.airborne_time > config.max_airborne_time else "torso fell"
                break
            ctrl_array[:] = torques
            if tick == push_tick:
                data.xfrc_applied[torso_id, 0] = push_force
            step(model, data, substeps)
            if tick == push_tick:
                data.xfrc_applied[torso_id, 0] = 0.0
            previous = m

    fit = np.array(fit_rows, dtype=float).reshape(-1, _F_COLUMNS)
    # Eq. (9): the sum over motors and ticks of |tau dtheta|, each torque held
    # over its tick; the last tick's motion ends at the final state m.
    angles = np.vstack([fit[:, _F_ANGLES], [[m.right.hip, m.right.ankle, m.left.hip, m.left.ankle]]])
    energy = float(np.abs(fit[:, _F_TORQUES] * np.diff(angles, axis=0)).sum())
    if any(data.warning[w].number for w in _BAD_STATE_WARNINGS):
        fall_reason = "diverged"  # also a bad control, which MuJoCo zeroes and goes on from
    final_state = SimState.capture(data, ctrl.snapshot()) if fall_reason != "diverged" else None
    elapsed = m.time - t0
    balance_time = elapsed if fall_reason or stop_after_steps is not None else duration
    distance = m.leg_state(ctrl.state.support).ankle_x - x0
    summary = {
        "steps": ctrl.state.steps - steps_at_start,
        "distance_m": distance,
        "balance_time_s": balance_time,
        "fell": fall_reason is not None,
        "fall_reason": fall_reason,
        "energy_J": energy,
        "cost_of_transport": (
            energy / (spec.total_mass * spec.gravity * distance) if distance > 0.01 else None
        ),
        "mean_speed_mps": distance / balance_time if balance_time > 0 else 0.0,
        "duration_s": duration,
        **gait_quality(fit, spec, config),
    }
    traj = Trajectory(
        time=fit[:, 0],
        torso_pitch=fit[:, 1],
        thigh=fit[:, 2:4],
        support=fit[:, 4].astype(np.int8),
        summary=summary,
        info={
            "gains": gains.to_dict(),
            "duration_s": duration,
            "control_period_s": period,
            "push": list(push) if push else None,
            "slope_deg": slope_deg,
            "mujoco_warnings": warnings[:5],
        },
        exchange_states=exchange_states,
        final_state=final_state,
    )
    if full:
        a = np.array(rows, dtype=float).reshape(-1, 9 + 9 + 4 + 4 + 2 + 2 + 2 + 1)
        traj.qpos, traj.qvel, traj.torque = a[:, 0:9], a[:, 9:18], a[:, 18:22]
        traj.contact_force, traj.filtered_force = a[:, 22:26], a[:, 26:28]
        traj.leg_mode = a[:, 28:30].astype(np.int8)
        traj.torso_com, traj.support_ankle_x = a[:, 30:32], a[:, 32]
    return traj
