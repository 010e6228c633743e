"""The simulation loop: control every Ts, physics sub-steps, push, slope, divergence.

One call of :func:`simulate` is one episode: build (or reuse) the MuJoCo
model, put the robot in its initial condition, then every control period read
the measurement, let the controller pick torques, and advance the physics by
``Ts / timestep`` steps with the torques held.  The episode ends at
``duration`` or when the controller's Robot Falling event fires.  A diverging
simulation ends as a fall with ``fall_reason == "diverged"``, never as an
exception: a state that is not finite, a controller torque that is not
finite (gains near the float range give inf - inf), MuJoCo resetting an
unstable state or warning of one.  The episode then ends at the last sound
tick, ``info["divergence"]`` says what diverged, ``info["divergence_kind"]``
which of :data:`DIVERGENCE_KINDS` it was, and ``info["mujoco_warnings"]``
holds MuJoCo's first messages; every number in the summary is finite.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from biped.control.config import ControllerConfig
from biped.control.controller import Controller, ControllerSnapshot, controller_params
from biped.control import events
from biped.control.modulation import Modulator
from biped.control.speed import segment_speeds
from biped.control.fsm import FsmState, Phase
from biped.control.layout import GEOMETRY, MEASUREMENT, PARAMS, RECORD, STATE
from biped.control.gains import Gains, load_gain_set
from biped.errors import BipedError, check_finite_number
from biped.robot.mujoco_messages import collect_warnings
from biped.robot.physics import Physics
from biped.robot.spec import RobotSpec
from biped.sim import gait, kernel, limits
from biped.sim.energy import JOINTS, energy_audit, mechanical_energy
from biped.sim.initial import InitialCondition
from biped.sim.runtime import BAD_STATE_WARNINGS, EpisodeRuntime  # noqa: F401 (BAD_STATE_WARNINGS: importable from here as before)
from biped.sim.runtime import check_slope, control_substeps
from biped.sim.section import config_modulators, section_point
from biped.sim.state import SimState, check_start
from biped.sim.terrain import REACH_SPEED, Terrain, check_terrain, flight_allowance, raise_fall_height
from biped.sim.trajectory import Trajectory

RECORD_MODES = ("full", "fitness")
#: What ``info["divergence_kind"]`` names (None when nothing diverged): "torques", the controller's
#: torques not finite (a gain near the float range); "state", qpos or qvel not finite; "mujoco",
#: MuJoCo resetting an unstable state or warning of one; "summary", a sound state whose audit
#: (energies, speeds) overflowed.
DIVERGENCE_KINDS = ("torques", "state", "mujoco", "summary")
#: The shortest balance time over which the summary reports a mean speed (s): over a fall within the
#: first ticks, the support ankle's jump when the support switches made +-21 m/s; a tenth of a
#: second is under a fifth of the shortest step of any shipped gait (0.55 s), so no walk loses its speed.
MIN_SPEED_TIME = 0.1  # s
_R = RECORD.at
_R_QPOS, _R_QVEL, _R_TOUCH, _R_TORQUE = (RECORD.slice(f) for f in ("qpos", "qvel", "touch", "torque"))
_R_FILTERED, _R_MODES, _R_COM = (RECORD.slice(f) for f in ("filtered", "modes", "com"))
_P_FALL_HEIGHT = PARAMS.at.fall_height
_P_MAX_AIRBORNE = PARAMS.at.max_airborne
def _check_push(push) -> tuple[float, float] | None:
    if push is None:
        return None
    if isinstance(push, str) or not isinstance(push, Sequence) or len(push) != 2:
        raise BipedError(f"push must be (time in s, impulse in N s), got {push!r}")
    t = check_finite_number(push[0], "push time")
    impulse = limits.check_push_impulse(push[1], "push impulse")
    if t < 0:
        raise BipedError(f"push time must be >= 0 s, got {t}")
    return t, impulse


def kernel_geometry(physics: Physics, spec: RobotSpec, slope: float) -> np.ndarray:
    """The kernel's geometry vector (layout GEOMETRY)."""
    geo = np.zeros(GEOMETRY.size)
    g = GEOMETRY.at
    geo[g.thigh], geo[g.shank] = spec.thigh_length, spec.shank_length
    geo[g.torso_half], geo[g.slope] = 0.5 * spec.torso_height, slope
    geo[GEOMETRY.slice("right")] = physics.leg_indices("right")
    geo[GEOMETRY.slice("left")] = physics.leg_indices("left")
    return geo


def _gait_quality(rec: np.ndarray, physics: Physics, spec: RobotSpec, config: ControllerConfig) -> dict[str, object]:
    """The summary's gait-quality entries (:func:`biped.sim.gait.gait_quality`) from the record."""
    qpos = rec[:, _R_QPOS]
    (hip_r, ankle_r, hip_l, ankle_l), (knee_r, knee_l) = physics.motor_qpos, physics.knee_qpos
    joints = {
        "hip_right": (qpos[:, hip_r], spec.hip_range),
        "ankle_right": (qpos[:, ankle_r], spec.ankle_range),
        "hip_left": (qpos[:, hip_l], spec.hip_range),
        "ankle_left": (qpos[:, ankle_l], spec.ankle_range),
        "knee_right": (qpos[:, knee_r], (0.0, spec.knee_max_flexion)),
        "knee_left": (qpos[:, knee_l], (0.0, spec.knee_max_flexion)),
    }
    return gait.gait_quality(rec[:, _R.support], rec[:, _R_TOUCH], rec[:, _R.saturated], joints,
                             config.contact_threshold)  # fmt: skip


def _non_finite_entries(summary: dict[str, object], prefix: str = "") -> list[str]:
    """The summary's numeric entries that are NaN or infinite, those of its nested tables included
    (``energy_audit.remainder_J``: a robot of 1e308 kg has an infinite energy, inf - inf is NaN)."""
    bad = []
    for key, value in summary.items():
        if isinstance(value, dict):
            bad += _non_finite_entries(value, f"{prefix}{key}.")
        elif isinstance(value, (int, float, np.floating)) and not isinstance(value, bool) and not math.isfinite(value):
            bad.append(f"{prefix}{key}")
    return bad


def _set_entry(summary: dict[str, object], dotted: str, value: float) -> None:
    *tables, key = dotted.split(".")
    for table in tables:
        summary = summary[table]
    summary[key] = value


def _audit(model, data, physics, spec, rec, end_time, fall_reason, push_tick, push_force, energy_start):
    """The summary's energy audit (biped.sim.energy), or None for an episode that diverged at once.

    The episode's last state is ``data``'s (after the final step, or at the
    fall tick, which no step followed) or, after a divergence, the last sound
    tick's, which is put back into ``data`` for its energy: the same end as
    eq. (9)'s work.  Runs last, since it leaves ``data``'s derived quantities
    (sensors, warm start) changed.
    """
    if fall_reason == "diverged":
        if not len(rec):
            return None
        data.qpos[:], data.qvel[:] = rec[-1, _R_QPOS], rec[-1, _R_QVEL]
    legs = [physics.leg_indices(side) for side in ("right", "left")]
    return energy_audit(
        time=np.append(rec[:, _R.time], end_time),
        qpos=np.vstack([rec[:, _R_QPOS], data.qpos]),
        qvel=np.vstack([rec[:, _R_QVEL], data.qvel]),
        torque=rec[:, _R_TORQUE],
        motors=physics.motor_qpos,
        joints={name: [leg[k] for leg in legs] for k, name in enumerate(JOINTS)},
        damping=model.dof_damping,
        push_tick=push_tick,
        push_force=push_force,
        torso_half_height=0.5 * spec.torso_height,
        energy_start=energy_start,
        energy_end=mechanical_energy(model, data, forward=True),
    )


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
    modulators: Modulator | Sequence[Modulator] | None = None,
    terrain: Terrain | None = None,
) -> Trajectory:
    """Simulates one walking episode.

    Args:
      gains: the controller's parameters, or a name/path for
        :func:`~biped.control.gains.load_gain_set`; a set's settings (its
        robot, controller, initial condition) apply where ``spec``,
        ``controller`` or ``initial`` is not given.
      duration: simulated time T_e in s (the paper's is 5.5): at least one
        control period and at most ``biped.sim.limits.MAX_DURATION`` (600
        s); it runs ``duration / control_period`` control ticks, rounded half up, (see
        :mod:`biped.sim.limits` for the rule and for longer walks).
      spec: the robot (default ``RobotSpec()``).
      push: optional ``(time_s, impulse_Ns)``, a push on the torso COM along
        the ground, positive forward, applied as a constant force over the
        one control period that contains ``time_s``, which must lie inside
        the episode.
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
      modulators: optional :class:`~biped.control.modulation.Modulator` (or a
        sequence, applied in order) that adjusts the controller's parameters
        at support exchanges and ticks (:mod:`biped.control.modulation`);
        None (the default) leaves them as they are, bit for bit.
      terrain: the ground's shape (:class:`~biped.sim.terrain.Terrain`:
        floor steps, rough ground), in the ground's frame; None or a flat one
        is the plain plane (bit for bit).

    Returns:
      The :class:`Trajectory`, with its ``summary``.

    Raises:
      BipedError: on bad arguments (never for a falling or diverging robot).
    """
    limits.check_config_types(spec=spec, controller=controller, initial=initial)  # a dict is not "not given"
    if start is not None:
        check_start(start)  # a SimState, finite (its sizes are checked against the model when it is applied)
    gain_set = load_gain_set(gains)  # a named set or file may carry the settings its gains need
    gains, settings = gain_set.gains, gain_set.settings
    spec = spec or RobotSpec.from_mapping(settings.get("robot", {}), source=f"the robot of {gain_set.source}")
    config = controller or ControllerConfig.from_mapping(settings.get("controller", {}), source=f"the controller of {gain_set.source}")
    initial = initial or InitialCondition.from_mapping(settings.get("initial", {}), source=f"the initial condition of {gain_set.source}")
    # The episode's cost and length first: bounded before anything is allocated (biped.sim.limits).
    n_ticks = limits.check_episode(duration, control_period=config.control_period, timestep=spec.timestep)
    duration = float(duration)
    slope_deg = check_slope(slope_deg)
    terrain = check_terrain(terrain)  # a flat Terrain is None: the plane
    push = _check_push(push)
    if push is not None:  # a push outside the episode would never be applied
        start_time = 0.0 if start is None else float(start.time)
        limits.check_push_time(push[0], duration=duration, control_period=config.control_period, start=start_time)
    if not isinstance(record, str) or record not in RECORD_MODES:
        raise BipedError(f"record must be one of {', '.join(RECORD_MODES)}, got {record!r}")
    control_substeps(config, spec)  # a control period that is not whole timesteps: refused before compiling

    if stop_after_steps is not None and (
        isinstance(stop_after_steps, bool) or not isinstance(stop_after_steps, int) or stop_after_steps < 1
    ):
        raise BipedError(f"stop_after_steps must be an integer >= 1, got {stop_after_steps!r}")

    # step_feedback, the caller's modulators, [controller] speed and start_phase (None: no hook is called)
    hooks = config_modulators(config, spec, modulators, fresh_start=start is None)
    speed, modulator = hooks.speed, hooks.chain
    # MuJoCo's warnings (compiling, the initial state, every step) go to the episode's info.
    with collect_warnings() as warnings:
        # The ground is built as far as the robot could get in the episode (biped.sim.terrain.Terrain.within).
        reach = (0.0 if start is None else float(start.qpos[0])) + REACH_SPEED * duration + 1.0
        world = EpisodeRuntime(spec, config, slope_deg=slope_deg, terrain=None if terrain is None else terrain.within(reach))
        world.reset(initial, start=start)
        model, data, physics, slope = world.model, world.data, world.physics, world.slope
        hooks.bind(data)
        if start is None:
            controller_state = Controller(gains, config=config, spec=spec)
            controller_state.reset(FsmState(support=initial.support, phase=Phase.BALANCE))
            snapshot = controller_state.snapshot()
        else:
            snapshot = start.controller
        energy_start = mechanical_energy(model, data, forward=False)  # the kinematics are current: no mj_forward
        t0 = world.t0
        x0 = physics.measure().leg_state(snapshot.state.support).ankle_x  # distance counts from here
        steps_at_start = snapshot.state.steps

        period = config.control_period
        # push time is on the episode's clock
        push_tick = None if push is None else world.schedule_push(*push)
        push_force = world.push_force(push_tick) if push is not None else 0.0

        # The arrays the compiled tick works on (biped.sim.kernel).
        st = np.array(snapshot.to_array(), dtype=float)
        params = np.array(controller_params(gains, config, spec), dtype=float)
        geo = kernel_geometry(physics, spec, slope)
        # Robot Falling measures the torso COM above the floor under the support foot (ground, m; 0 on the plane)
        fall_height = params[_P_FALL_HEIGHT]
        ground = raise_fall_height(params, fall_height, terrain, physics, st)
        if terrain is not None:  # and a foot may fall off an edge
            params[_P_MAX_AIRBORNE] += flight_allowance(terrain, spec.gravity)
        if modulator is not None:
            params0 = params.copy()
            params0.flags.writeable = False
            modulator.reset(params0)
            if start is not None and start.at_exchange:  # a section point: its step is fed back as in the walk
                modulator.at_exchange(section_point(start, ground), params)
        meas = np.zeros(MEASUREMENT.size)
        rec = np.zeros((n_ticks, RECORD.size))
        qpos, qvel, touch, ctrl = data.qpos, data.qvel, data.sensordata, data.ctrl
        tick_fn, step, reset_by_mujoco = kernel.episode_tick, world.step, world.reset_by_mujoco
        exchange_states: list[SimState] = []
        exchanged = False
        fall_reason = None
        divergence = None  # what diverged, in words
        divergence_kind = None  # and which of DIVERGENCE_KINDS
        recorded = 0
        for tick in range(n_ticks + 1):
            # MuJoCo resets the data (time back to 0) when the state turns bad.
            if reset_by_mujoco(tick):
                fall_reason = "diverged"
                divergence = f"MuJoCo reset an unstable state during the tick from {t0 + (tick - 1) * period:.3f} s"
                divergence_kind = "mujoco"
                break
            if exchanged:  # the Poincaré section: the first tick after a support exchange
                exchanged = False
                exchange_states.append(SimState.capture(data, ControllerSnapshot.from_array(st), at_exchange=True))
                if stop_after_steps is not None and st[STATE.at.steps] - steps_at_start >= stop_after_steps:
                    break
                ground = raise_fall_height(params, fall_height, terrain, physics, st)
                if modulator is not None and tick < n_ticks:
                    modulator.at_exchange(section_point(exchange_states[-1], ground), params)
            if tick == n_ticks:
                break
            if modulator is not None:
                modulator.at_tick(tick, float(data.time), params)
            status = tick_fn(qpos, qvel, touch, data.time, st, params, geo, meas, rec, tick, ctrl)
            if status & kernel.DIVERGED:
                fall_reason = "diverged"
                if status & kernel.BAD_TORQUE:  # the tick is recorded, at zero torque
                    recorded = tick + 1
                    divergence = f"the controller's torques are not finite at {data.time:.3f} s"
                    divergence_kind = "torques"
                else:
                    divergence = f"the state (qpos, qvel) is not finite at {data.time:.3f} s"
                    divergence_kind = "state"
                break
            recorded = tick + 1
            exchanged = bool(status & kernel.EXCHANGED)
            if status & kernel.FELL:
                fall_reason = events.fall_reason(st[STATE.at.airborne], params[_P_MAX_AIRBORNE])
                break
            step(tick)
    if world.warned_bad_state():
        fall_reason = "diverged"  # also a bad control, which MuJoCo zeroes and goes on from
        divergence = divergence or "MuJoCo warned of an unstable state"
        divergence_kind = divergence_kind or "mujoco"
    rec = rec[:recorded]
    controller_end = ControllerSnapshot.from_array(st)

    # The episode's end: the fall tick, the last sound tick after a divergence, or the final state.
    motors = physics.motor_qpos
    if fall_reason == "diverged":
        end_time = rec[-1, _R.time] if recorded else t0
        end_ankle_x = rec[-1, _R.ankle_x] if recorded else x0
        end_angles = rec[-1:, _R_QPOS][:, motors] if recorded else np.zeros((1, 4))
        final_state = None
    else:
        at_section = bool(exchange_states) and exchange_states[-1].time == data.time  # stopped after steps
        final_state = SimState.capture(data, controller_end, at_exchange=at_section)
        if fall_reason is None:
            end_time = float(data.time)
            end_ankle_x = physics.measure().leg_state(controller_end.state.support).ankle_x
        else:  # the fall tick is the last recorded row
            end_time, end_ankle_x = rec[-1, _R.time], rec[-1, _R.ankle_x]
        end_angles = data.qpos[motors][None, :]
    # Eq. (9): the sum over motors and ticks of |tau dtheta|, each torque held over its tick.
    angles = np.vstack([rec[:, _R_QPOS][:, motors], end_angles])
    work = np.cumsum(gait.motor_work_terms(rec[:, _R_TORQUE], angles).sum(axis=1))  # J, after each tick
    energy = float(work[-1]) if work.size else 0.0
    elapsed = end_time - t0
    balance_time = elapsed if fall_reason or stop_after_steps is not None else duration
    distance = end_ankle_x - x0
    with collect_warnings() as audit_warnings:  # its forward pass warns too, on a robot MuJoCo cannot integrate
        audit = _audit(model, data, physics, spec, rec, end_time, fall_reason, push_tick, push_force, energy_start)
    warnings.extend(audit_warnings)
    summary = {
        "steps": controller_end.state.steps - steps_at_start,
        "distance_m": distance,
        "balance_time_s": balance_time,
        "fell": fall_reason is not None,
        "fall_reason": fall_reason,
        "energy_J": energy,
        "cost_of_transport": gait.cost_of_transport(energy, distance, spec.total_mass, spec.gravity),
        "mean_speed_mps": distance / balance_time if balance_time >= MIN_SPEED_TIME else 0.0,
        # over every control tick of the record, as F_u (biped.criteria) over the scored episode
        "mean_abs_torso_pitch_rad": float(np.abs(physics.angles(rec[:, _R_QPOS])[0]).mean()) if len(rec) else 0.0,
        "duration_s": duration,
        **_gait_quality(rec, physics, spec, config),
        "energy_audit": audit,
    }
    if speed is not None:  # each segment's speed after settling against its command
        summary["speed_command"] = str(speed.command)
        summary["speed_segments"] = segment_speeds(speed.command, rec[:, _R.time], rec[:, _R.com], end_time)
    not_finite = _non_finite_entries(summary)
    if not_finite:  # the kernel checks the state every tick; a sound state can still overflow the audit's energies
        for key in not_finite:
            _set_entry(summary, key, 0.0)
        summary["fell"], summary["fall_reason"] = True, "diverged"
        divergence = f"{divergence + '; ' if divergence else ''}{', '.join(not_finite)} not finite, reported as 0"
        divergence_kind = divergence_kind or "summary"
    summary = gait.plain(summary)  # plain floats and ints, fallen or not
    torso_pitch, thigh = physics.angles(rec[:, _R_QPOS])
    traj = Trajectory(
        time=rec[:, _R.time].copy(),
        torso_pitch=torso_pitch,
        thigh=thigh,
        support=rec[:, _R.support].astype(np.int8),
        support_ankle_x=rec[:, _R.ankle_x] - x0,
        work=work,
        summary=summary,
        info={
            "gains": gains.to_dict(),
            "duration_s": duration,
            "total_mass_kg": spec.total_mass,
            "gravity": spec.gravity,
            "control_period_s": period,
            "push": list(push) if push else None,
            "slope_deg": slope_deg,
            "terrain": None if terrain is None else terrain.to_dict(),
            "mujoco_warnings": warnings[:5],
            "divergence": divergence,
            "divergence_kind": divergence_kind,
        },
        exchange_states=exchange_states,
        final_state=final_state,
    )
    if record == "full":
        traj.qpos, traj.qvel = rec[:, _R_QPOS].copy(), rec[:, _R_QVEL].copy()
        traj.torque, traj.contact_force = rec[:, _R_TORQUE].copy(), rec[:, _R_TOUCH].copy()
        traj.filtered_force = rec[:, _R_FILTERED].copy()
        traj.leg_mode = rec[:, _R_MODES].astype(np.int8)
        traj.torso_com = rec[:, _R_COM].copy()
    return traj
