"""The energy audit of an episode: where the motors' work goes.

Every walk summary carries an ``energy_audit`` mapping (J, over the episode):

* ``motor_positive_J``, ``motor_negative_J``: the motors' signed work
  ``tau dtheta``, per motor and control tick (each torque is held over its
  tick, so ``tau (theta_end - theta_start)`` is the tick's exact work),
  summed separately where it is positive (the motor drives the joint) and
  negative (the joint drives the motor back, as a brake).  Their difference
  ``positive - negative`` is eq. (9)'s ``sum |tau dtheta|``, the summary's
  ``energy_J``, which stays computed as before;
* ``push_J``: the work of the torso push, if any (force times the torso
  COM's displacement along the ground over the push tick);
* ``damping_J``: the joint damping's dissipation ``sum b omega^2 dt`` over all
  six joints (``damping_by_joint_J`` splits it into hips, knees and ankles,
  both sides together), by the trapezoid rule on each tick's start and end
  velocities;
* ``mechanical_energy_change_J``: the change of kinetic, gravitational and
  spring (ankle and torso-thigh) potential energy from the first to the last
  state, as MuJoCo computes them (``mj_energyPos``/``mj_energyVel``; gravity
  tilted for a slope);
* ``remainder_J``: what is left, ``motor + push - damping - change``: the
  work the contacts (impacts, friction, the soft contact's give) and the
  kneecap stop take out, together with the physics integrator's own
  dissipation during those impacts.

The books thus balance by construction; what makes them worth reading is that
each term is measured on its own.  ``tests/test_energy.py`` replays episodes
one physics step at a time and measures the contacts' and kneecap's work
directly (``qfrc_constraint . dq``): the summary's damping agrees with the
step-by-step ``b v^2 h`` to within 1.2e-3 of itself, and with the constraint
work so measured the books close to within 2.5 % of the motors' positive
work, the semi-implicit integrator's own dissipation, which halves with the
timestep (``benchmarks/energy_audit.py --duration 20``: p0, walker, paper,
learned).

The audit costs a few vectorised passes over the record and two energy
evaluations: 0.9 % of a 5.5 s evaluation (``benchmarks/rollout.py``,
``audit_fraction``).
"""

from __future__ import annotations

import mujoco
import numpy as np

#: The audit's keys, in display order.
AUDIT_KEYS = (
    "motor_positive_J",
    "motor_negative_J",
    "push_J",
    "damping_J",
    "damping_by_joint_J",
    "mechanical_energy_change_J",
    "remainder_J",
)
JOINTS = ("hip", "knee", "ankle")


def mechanical_energy(model: mujoco.MjModel, data: mujoco.MjData, *, forward: bool) -> float:
    """J, the kinetic plus potential (gravity and joint springs) energy of ``data``'s state.

    Args:
      model, data: the robot and its state.
      forward: run ``mj_forward`` first (needed after ``mj_step``, whose
        kinematics lag the state by one step); False when ``data``'s
        kinematics are already those of its ``qpos`` and ``qvel`` (right after
        ``mj_forward``), which leaves everything but ``data.energy`` alone.
    """
    if forward:
        mujoco.mj_forward(model, data)
    mujoco.mj_energyPos(model, data)
    mujoco.mj_energyVel(model, data)
    return float(data.energy[0] + data.energy[1])


def energy_audit(
    *,
    time: np.ndarray,
    qpos: np.ndarray,
    qvel: np.ndarray,
    torque: np.ndarray,
    motors: list[int],
    joints: dict[str, list[int]],
    damping: np.ndarray,
    push_tick: int | None,
    push_force: float,
    torso_half_height: float,
    energy_start: float,
    energy_end: float,
) -> dict[str, object]:
    """The audit of one episode from its per-tick record.

    Args:
      time: (N + 1,) s, the start of every recorded tick, then the end.
      qpos, qvel: (N + 1, 9), the state at those instants.
      torque: (N, 4) N m, the motor torques held over each tick (ctrl order).
      motors: the qpos columns of the motors, in ctrl order.
      joints: ``"hip"``/``"knee"``/``"ankle"`` -> their qpos columns (both sides).
      damping: (9,) N m s/rad, each dof's damping (MjModel.dof_damping).
      push_tick: the tick the push force acted over, or None.
      push_force: N, along the ground, on the torso COM.
      torso_half_height: m, hip axis to torso COM.
      energy_start, energy_end: J, :func:`mechanical_energy` at the first and last instant.

    Returns:
      The mapping described in the module docstring (AUDIT_KEYS), in J.
    """
    with np.errstate(over="ignore", invalid="ignore"):  # a robot near the float range: simulate reports it diverged
        return _audit(time, qpos, qvel, torque, motors, joints, damping, push_tick, push_force, torso_half_height,
                      energy_start, energy_end)


def _audit(time, qpos, qvel, torque, motors, joints, damping, push_tick, push_force, torso_half_height, energy_start,
           energy_end) -> dict[str, object]:
    work = torque * np.diff(qpos[:, motors], axis=0)  # (N, 4), J per motor and tick
    positive = float(work[work > 0].sum())
    negative = float(work[work < 0].sum())
    dt = np.diff(time)
    # trapezoid rule on b omega^2 between a tick's start and end velocities
    power = damping * qvel**2  # (N + 1, 9), W
    per_dof = (0.5 * (power[:-1] + power[1:]) * dt[:, None]).sum(axis=0)
    by_joint = {name: float(per_dof[columns].sum()) for name, columns in joints.items()}
    damping_total = float(per_dof.sum())
    push = 0.0
    if push_tick is not None and 0 <= push_tick < len(dt):
        com_x = qpos[push_tick : push_tick + 2, 0] + torso_half_height * np.sin(qpos[push_tick : push_tick + 2, 2])
        push = float(push_force * (com_x[1] - com_x[0]))
    change = energy_end - energy_start
    return {
        "motor_positive_J": positive,
        "motor_negative_J": negative,
        "push_J": push,
        "damping_J": damping_total,
        "damping_by_joint_J": by_joint,
        "mechanical_energy_change_J": change,
        "remainder_J": positive + negative + push - damping_total - change,
    }


def replay_audit(traj, *, spec=None, initial=None, start=None) -> dict[str, float]:
    """The reference audit: replays an episode's torques one physics step at a time.

    Far slower than the summary's audit (a Python loop over physics steps),
    it measures every flow of energy where the integrator makes it, for
    checking the cheap one (tests/test_energy.py, benchmarks/energy_audit.py).
    Per step, with MuJoCo's semi-implicit integrator (``v' = v + h a``,
    ``q' = q + h v'``, damping taken implicitly at ``v'``):

    * motor work ``ctrl . dq`` (summed per tick and motor before it is split
      by sign, as the summary's), push work ``J^T F . dq`` (``J`` the torso
      COM's Jacobian);
    * damping ``h sum b v'^2``;
    * constraint work ``qfrc_constraint . dq``: the contacts (impacts,
      friction, the soft contact's give), the kneecap stop and, on a robot
      with ``hip_mechanism = "bisecting"``, its joint equality, whose own
      share ``equality_J`` is ``(J_eq^T f_eq) . dq`` over the equality rows
      (an ideal coupling does no work; MuJoCo's soft one does a little);
    * ``integrator_J``: what is left once all of them and the change of
      mechanical energy are counted, the integrator's own dissipation
      (``(h^2 / 2) f^T M^-1 f`` per step to first order, so it halves with
      the timestep).

    The replay checks, tick by tick, that it is the recorded episode bit for
    bit (the controller only sets ``ctrl``, so replaying its torques from the
    same first state reproduces the motion exactly).

    Args:
      traj: a trajectory recorded with ``record="full"`` by :func:`biped.simulate`
        (its ``info`` gives the slope and the push) that did not diverge.
      spec: the robot it was simulated with (default ``RobotSpec()``).
      initial: its initial condition (default ``InitialCondition()``), or
      start: the SimState it was started from.

    Returns:
      J: motor_positive_J, motor_negative_J, push_J, damping_J,
      constraint_J (negative: taken out), equality_J (the part of
      constraint_J done by the equality constraints; 0 without any),
      mechanical_energy_change_J and integrator_J.

    Raises:
      AssertionError: if the replay leaves the recorded episode.
    """
    from biped.control.config import ControllerConfig
    from biped.robot.spec import RobotSpec
    from biped.sim.runtime import EpisodeRuntime

    if traj.qpos is None or traj.summary["fall_reason"] == "diverged":
        raise ValueError("replay_audit needs a full record of an episode that did not diverge")
    spec = spec or RobotSpec()
    period = traj.info["control_period_s"]
    from biped.sim.terrain import Terrain

    terrain = traj.info.get("terrain")  # a record from before terrain existed has none: the plane
    terrain = None if terrain is None else Terrain.from_mapping(terrain, source="the trajectory's info")
    world = EpisodeRuntime(spec, ControllerConfig(control_period=period), slope_deg=traj.info["slope_deg"],
                           terrain=terrain, shared=False)  # fmt: skip
    world.reset(initial, start=start)
    model, data = world.model, world.data
    push = traj.info["push"]
    if push is not None:
        world.schedule_push(*push)
    # a fall ends the episode at the fall tick, before its step
    stepped = len(traj.time) - (1 if traj.summary["fell"] else 0)

    h = model.opt.timestep
    damping = model.dof_damping.copy()
    motors = [model.jnt_qposadr[model.actuator_trnid[a, 0]] for a in range(model.nu)]
    jacp = np.zeros((3, model.nv))
    energy_start = mechanical_energy(model, data, forward=False)
    positive = negative = push_work = dissipated = constraint = equality = 0.0
    equality_force, equality_qfrc = np.zeros(0), np.zeros(model.nv)
    for k in range(stepped):
        if not np.array_equal(data.qpos, traj.qpos[k]):
            raise AssertionError(f"the replay left the recorded episode at tick {k}")
        data.ctrl[:] = traj.torque[k]
        tick_work = np.zeros(len(motors))

        def audit_substep(before: np.ndarray, push_force: float) -> None:
            nonlocal dissipated, constraint, equality, push_work, tick_work, equality_force
            dq = data.qpos - before
            tick_work += traj.torque[k] * dq[motors]
            dissipated += h * float(damping @ data.qvel**2)
            constraint += float(data.qfrc_constraint @ dq)
            if model.neq:  # the equality rows' forces alone, through the step's constraint Jacobian
                if len(equality_force) != data.nefc:
                    equality_force = np.zeros(data.nefc)
                rows = data.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY
                equality_force[:] = np.where(rows, data.efc_force, 0.0)
                mujoco.mj_mulJacTVec(model, data, equality_qfrc, equality_force)
                equality += float(equality_qfrc @ dq)
            if push_force:  # the kinematics are still the step's start's, where the force acted
                mujoco.mj_jacBodyCom(model, data, jacp, None, world.torso_id)
                push_work += float(push_force * jacp[0] @ dq)

        world.step_substeps(k, audit_substep)
        positive += float(tick_work[tick_work > 0].sum())
        negative += float(tick_work[tick_work < 0].sum())
    change = mechanical_energy(model, data, forward=True) - energy_start
    return {
        "motor_positive_J": positive,
        "motor_negative_J": negative,
        "push_J": push_work,
        "damping_J": dissipated,
        "constraint_J": constraint,
        "equality_J": equality,
        "mechanical_energy_change_J": change,
        "integrator_J": positive + negative + push_work - dissipated + constraint - change,
    }
