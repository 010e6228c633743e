"""The energy audit against a step-by-step replay that measures every flow on its own."""

import dataclasses

import mujoco
import numpy as np
import pytest

from biped.robot.mjcf import build_model
from biped.robot.physics import Physics
from biped.robot.spec import RobotSpec
from biped.sim.energy import AUDIT_KEYS, energy_audit, mechanical_energy, replay_audit
from biped.sim.initial import InitialCondition, apply_initial_condition
from biped.sim.simulate import simulate

# Tolerances, from `python benchmarks/energy_audit.py --duration 20` (p0, walker,
# paper, learned): the per-tick trapezoid damping was within 1.2e-3 of the
# step-by-step h b v'^2 (1.5e-3 at a 0.5 ms step); the books, with the
# contacts' and kneecap's work measured by the replay, closed to within 2.5 %
# of the motors' positive work, the semi-implicit integrator's own
# dissipation (1.1 % at a 0.5 ms step: it halves with the step).
DAMPING_TOLERANCE = 3e-3  # relative
CLOSURE_TOLERANCE = 0.04  # of the motors' positive work

CASES = {
    "walker": dict(gains="walker"),
    "p0 (falls)": dict(gains="p0"),
    "paper": dict(gains="paper"),
    "learned": dict(gains="learned"),
    "pushed uphill": dict(gains="walker", push=(1.2, -1.0), slope_deg=2.0),
    "pushed forward": dict(gains="learned", push=(2.0, 2.0)),
}


@pytest.fixture(scope="module", params=list(CASES))
def episode(request):
    kwargs = dict(CASES[request.param])
    traj = simulate(kwargs.pop("gains"), **kwargs)
    return traj, replay_audit(traj)


def test_the_audit_has_every_term(episode):
    audit = episode[0].summary["energy_audit"]
    assert tuple(audit) == AUDIT_KEYS
    assert audit["motor_positive_J"] > 0 > audit["motor_negative_J"]
    assert audit["damping_J"] > 0 and all(v > 0 for v in audit["damping_by_joint_J"].values())
    assert sum(audit["damping_by_joint_J"].values()) == pytest.approx(audit["damping_J"], rel=1e-12)


def test_positive_and_negative_motor_work_make_eq9(episode):
    s = episode[0].summary
    audit = s["energy_audit"]
    assert audit["motor_positive_J"] - audit["motor_negative_J"] == pytest.approx(s["energy_J"], rel=1e-12)


def test_each_term_matches_the_step_by_step_replay(episode):
    traj, replay = episode
    audit = traj.summary["energy_audit"]
    for key in ("motor_positive_J", "motor_negative_J", "mechanical_energy_change_J"):
        assert audit[key] == pytest.approx(replay[key], rel=1e-9, abs=1e-9), key
    assert audit["damping_J"] == pytest.approx(replay["damping_J"], rel=DAMPING_TOLERANCE)
    assert audit["push_J"] == pytest.approx(replay["push_J"], rel=1e-3, abs=1e-9)
    if traj.info["push"]:
        assert audit["push_J"] * traj.info["push"][1] > 0  # a push along the motion does positive work


def test_the_books_balance_with_the_contact_work_measured_on_its_own(episode):
    # motor work + push - damping - (work the contacts and the kneecap took out) = change of mechanical energy
    traj, replay = episode
    audit = traj.summary["energy_audit"]
    motor = audit["motor_positive_J"] + audit["motor_negative_J"]
    closure = motor + audit["push_J"] - audit["damping_J"] + replay["constraint_J"] - audit["mechanical_energy_change_J"]
    assert abs(closure) <= CLOSURE_TOLERANCE * audit["motor_positive_J"]
    # and the summary's remainder is that contact work plus the integrator's dissipation
    assert audit["remainder_J"] == pytest.approx(-replay["constraint_J"] + replay["integrator_J"], abs=DAMPING_TOLERANCE * audit["damping_J"])
    assert replay["constraint_J"] < 0  # impacts and friction take energy out


def test_the_integrators_share_halves_with_the_timestep():
    fine = dataclasses.replace(RobotSpec(), timestep=0.0005)
    coarse = replay_audit(simulate("walker"))
    finer = replay_audit(simulate("walker", spec=fine), spec=fine)
    assert 0 < finer["integrator_J"] < 0.7 * coarse["integrator_J"]


def test_a_restarted_episode_is_audited_from_its_start():
    whole = simulate("learned", duration=4.0)
    state = whole.exchange_states[2]
    rest = simulate("learned", duration=4.0 - state.time, start=state)
    audit = rest.summary["energy_audit"]
    replay = replay_audit(rest, start=state)
    assert audit["motor_positive_J"] == pytest.approx(replay["motor_positive_J"], rel=1e-9)
    assert audit["mechanical_energy_change_J"] == pytest.approx(replay["mechanical_energy_change_J"], abs=1e-9)
    assert audit["motor_positive_J"] < whole.summary["energy_audit"]["motor_positive_J"]


def test_mechanical_energy_is_kinetic_gravity_and_springs():
    spec = RobotSpec()
    model = build_model(spec)
    data = mujoco.MjData(model)
    physics = Physics(model, data, spec)
    apply_initial_condition(physics, InitialCondition(), spec)
    data.qpos[physics.motor_qpos] += 0.1  # load the hip and ankle springs
    mujoco.mj_forward(model, data)
    mass = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, mass)
    kinetic = 0.5 * data.qvel @ mass @ data.qvel
    gravity = spec.gravity * float(model.body_mass @ data.xipos[:, 2])
    springs = 0.5 * float(model.jnt_stiffness @ data.qpos**2)  # every joint is 1-dof, rest angle 0
    assert springs > 0.1
    assert mechanical_energy(model, data, forward=False) == pytest.approx(kinetic + gravity + springs, rel=1e-12)


def test_the_audit_is_the_same_in_both_record_modes():
    assert simulate("walker", record="fitness").summary == simulate("walker").summary


def _hand_audit(push_tick):
    """Two ticks of 0.1 s with two motors, one damped dof and the torso pushed (worked by hand below)."""
    qpos, qvel = np.zeros((3, 9)), np.zeros((3, 9))
    qpos[:, 3], qpos[:, 4] = [0.0, 0.1, 0.3], [0.0, -0.2, -0.2]  # the motors' angles
    qpos[:, 0], qpos[:, 2] = [0.0, 0.1, 0.25], [0.0, 0.0, np.arcsin(0.5)]  # hip x and torso pitch
    qvel[:, 3] = [1.0, 3.0, 1.0]
    damping = np.zeros(9)
    damping[3] = 0.5
    return energy_audit(time=np.array([0.0, 0.1, 0.2]), qpos=qpos, qvel=qvel, torque=np.array([[2.0, 1.0], [-1.0, 5.0]]),
                        motors=[3, 4], joints={"hip": [3], "knee": [4], "ankle": [5]}, damping=damping,
                        push_tick=push_tick, push_force=10.0, torso_half_height=0.2, energy_start=1.0, energy_end=1.5)  # fmt: skip


def test_the_audit_by_hand():
    """Work 2 * 0.1 = 0.2 J driving, 1 * -0.2 + -1 * 0.2 = -0.4 J braking (5 N m over no motion: none); damping
    0.5 (1 + 9) / 2 * 0.1 + 0.5 (9 + 1) / 2 * 0.1 = 0.5 J, all in the hip; the push of 10 N over tick 1 moves the
    torso COM from 0.1 m to 0.25 + 0.2 sin(30 deg) = 0.35 m: 2.5 J; over tick 0 from 0 to 0.1 m: 1 J."""
    a = _hand_audit(1)
    assert a["motor_positive_J"] == pytest.approx(0.2) and a["motor_negative_J"] == pytest.approx(-0.4)
    assert a["damping_J"] == pytest.approx(0.5) and a["damping_by_joint_J"] == pytest.approx({"hip": 0.5, "knee": 0.0, "ankle": 0.0})
    assert a["push_J"] == pytest.approx(2.5) and a["mechanical_energy_change_J"] == 0.5
    assert a["remainder_J"] == pytest.approx(0.2 - 0.4 + 2.5 - 0.5 - 0.5)
    assert _hand_audit(0)["push_J"] == pytest.approx(1.0)  # a push in the first tick counts
    for outside in (None, 2, -1):  # no push, or one past the record's last tick (the walk ended first)
        assert _hand_audit(outside)["push_J"] == 0.0


def test_replay_needs_a_full_record_that_did_not_diverge():
    from types import SimpleNamespace

    with pytest.raises(ValueError, match="needs a full record"):
        replay_audit(SimpleNamespace(qpos=None, summary={"fall_reason": None}))  # record="fitness"
    with pytest.raises(ValueError, match="did not diverge"):
        replay_audit(SimpleNamespace(qpos=np.zeros((2, 9)), summary={"fall_reason": "diverged"}))


def test_the_replay_leaves_a_live_episodes_world_alone():
    """The replay builds its own model and data: an episode in progress on this thread's cached world
    (the one simulate and the envs share) is not reset under it."""
    from biped.control.config import ControllerConfig
    from biped.sim.runtime import EpisodeRuntime

    traj = simulate("walker", duration=0.3)
    live = EpisodeRuntime(RobotSpec(), ControllerConfig(control_period=traj.info["control_period_s"]))
    live.reset()
    live.data.qpos[0] += 0.123  # somewhere no reset puts it
    snapshot = live.data.qpos.copy()
    replay_audit(traj)
    np.testing.assert_array_equal(live.data.qpos, snapshot)


def test_the_bisecting_hip_does_next_to_no_work_and_the_books_still_close():
    """walker with [robot] hip_mechanism = "bisecting" (2 steps, a fall at 0.59 s): the joint equality's own
    work, (J_eq^T f_eq) . dq step by step, was 8.7e-4 J against the motors' 20.6 J (4e-5 of it; MuJoCo's default
    solimp 1.0e-2 J, a 20 ms solref 6.2e-2 J); the summary's remainder is still the constraints' work plus the
    integrator's share, which was 4.9 % of the motors' positive work here (1.8 % over the same 0.6 s without the
    mechanism: the stiff coupling's forces through the fall), under 6 %."""
    from biped import load_gains
    from biped.sim.config import SimConfig

    gains = load_gains("walker")
    sim = SimConfig.for_gains(gains)
    spec = dataclasses.replace(sim.robot, hip_mechanism="bisecting")
    traj = simulate(gains, duration=2.0, spec=spec, controller=sim.controller, initial=sim.initial, record="full")
    replay = replay_audit(traj, spec=spec, initial=sim.initial)
    audit = traj.summary["energy_audit"]
    assert abs(replay["equality_J"]) < 1e-3 * audit["motor_positive_J"]
    assert audit["remainder_J"] == pytest.approx(-replay["constraint_J"] + replay["integrator_J"], abs=DAMPING_TOLERANCE * audit["damping_J"])
    assert 0 < replay["integrator_J"] < 0.06 * audit["motor_positive_J"]
    assert replay_audit(simulate(gains, duration=0.3, spec=sim.robot, controller=sim.controller, initial=sim.initial))["equality_J"] == 0.0
