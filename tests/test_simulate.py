import dataclasses
import json
import math

import mujoco
import numpy as np
import pytest

from biped.control.fsm import LegMode
from biped.control.gains import Gains, load_gains
from biped.errors import BipedError
from biped.robot.mjcf import build_model
from biped.robot.physics import Physics
from biped.robot.spec import RobotSpec
from biped.sim.initial import InitialCondition, apply_initial_condition
from biped.sim.simulate import simulate
from biped.sim.trajectory import SUMMARY_KEYS, Trajectory


@pytest.fixture(scope="module")
def p0():
    return simulate("p0")


@pytest.fixture(scope="module")
def walker():
    return simulate("walker")


def _initial_physics():
    spec = RobotSpec()
    m = build_model(spec)
    d = mujoco.MjData(m)
    p = Physics(m, d, spec)
    apply_initial_condition(p, InitialCondition(), spec)
    mujoco.mj_forward(m, d)
    return m, d, p


def test_initial_posture_touches_the_ground_without_penetration():
    m, d, p = _initial_physics()
    r = RobotSpec().contact_radius
    for point in ("heel_right", "toe_right"):
        assert d.geom(point).xpos[2] - r == pytest.approx(0.0, abs=1e-9)
    for point in ("heel_left", "toe_left"):
        assert d.geom(point).xpos[2] - r > 0.005  # the swing foot is clear
    assert p.ankle_x("right") == pytest.approx(0.0)


def test_initial_velocity_is_the_papers_with_the_support_foot_still():
    m, d, p = _initial_physics()
    vel = np.zeros(6)
    torso = m.body("torso").id
    mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_BODY, torso, vel, 0)
    assert vel[3] == pytest.approx(0.75)  # linear x at the torso COM (world frame)
    mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_BODY, m.body("foot_right").id, vel, 0)
    assert np.allclose(vel, 0.0, atol=1e-9)


def test_no_drop_at_the_start(p0):
    # the stance foot carries the weight from the first milliseconds without a fall of the torso
    com_z = p0.torso_com[:20, 1]  # the first 60 ms
    assert np.ptp(com_z) < 0.003
    assert p0.contact_force[5, :2].sum() > 0.5 * RobotSpec().total_mass * 9.81


def test_p0_walks_a_few_steps_then_falls(p0):
    s = p0.summary
    assert s["fell"] and s["fall_reason"] == "torso fell"
    assert 3 <= s["steps"] <= 6
    assert 1.0 < s["balance_time_s"] < 4.0


def test_walker_walks_the_whole_episode(walker):
    s = walker.summary
    assert not s["fell"] and s["balance_time_s"] == 5.5
    assert s["steps"] >= 6 and s["distance_m"] > 2.0
    # legs alternate: every exchange flips the support
    flips = np.count_nonzero(np.diff(walker.support))
    assert flips == s["steps"]


def test_summary_keys_and_consistency(walker):
    s = walker.summary
    assert tuple(s) == SUMMARY_KEYS
    assert s["cost_of_transport"] == pytest.approx(s["energy_J"] / (RobotSpec().total_mass * 9.81 * s["distance_m"]))
    assert s["mean_speed_mps"] == pytest.approx(s["distance_m"] / s["balance_time_s"])
    assert s["distance_m"] == pytest.approx(walker.support_ankle_x[-1], abs=0.05)


def test_energy_is_eq9_over_the_recorded_torques(walker):
    # |tau d theta| summed over the four motors, torque held over each tick
    q = walker.qpos[:, [3, 5, 6, 8]]  # hip_r, ankle_r, hip_l, ankle_l
    dq = np.diff(q, axis=0)
    approx = np.abs(walker.torque[:-1] * dq).sum()
    assert walker.summary["energy_J"] == pytest.approx(approx, rel=0.02)


def test_deterministic_bit_identical():
    a, b = simulate("p0"), simulate("p0")
    for name in ("qpos", "qvel", "torque", "contact_force", "time"):
        assert np.array_equal(getattr(a, name), getattr(b, name))
    assert a.summary == b.summary


def test_fitness_record_has_the_same_summary(p0):
    lean = simulate("p0", record="fitness")
    assert lean.summary == p0.summary
    assert lean.qpos is None
    assert np.array_equal(lean.torso_pitch, p0.torso_pitch)


def test_every_leg_mode_occurs_in_a_walk(walker):
    seen = set(np.unique(walker.leg_mode).tolist())
    assert {LegMode.SWING, LegMode.PUSH_OFF, LegMode.LANDING, LegMode.BALANCE} <= seen


def test_push_changes_the_walk(walker):
    pushed = simulate("walker", push=(1.0, 3.0))
    i = np.searchsorted(walker.time, 1.0) + 2  # the first tick after the push
    assert pushed.qvel[i, 0] > walker.qvel[i, 0] + 0.2  # forward push: faster torso
    assert np.array_equal(pushed.qpos[: i - 20], walker.qpos[: i - 20])  # identical before the push


def test_slope_tilts_gravity():
    up = simulate("walker", slope_deg=5.0, duration=1.0)
    flat = simulate("walker", duration=1.0)
    assert up.summary["distance_m"] < flat.summary["distance_m"]


def test_diverging_simulation_ends_as_a_fall_not_an_exception():
    # an absurdly stiff ankle spring (integrated explicitly) makes the physics blow up
    spec = dataclasses.replace(RobotSpec(), ankle_stiffness=1e9)
    traj = simulate("walker", spec=spec, duration=1.0)
    assert traj.summary["fell"]
    assert traj.summary["fall_reason"] == "diverged"
    assert traj.info["mujoco_warnings"]
    assert 0.0 <= traj.summary["balance_time_s"] < 1.0
    assert np.isfinite(traj.summary["energy_J"])


@pytest.mark.parametrize(
    "kwargs, fragment",
    [
        (dict(duration=-1.0), "duration must be > 0"),
        (dict(duration=float("nan")), "duration must be finite"),
        (dict(push=(1.0,)), "push must be"),
        (dict(push=(1.0, "hard")), "push impulse must be a number"),
        (dict(slope_deg=45.0), "slope must be within"),
        (dict(record="everything"), "record must be one of"),
        (dict(record=np.array(["full"])), "record must be one of"),  # an array: was NumPy's ambiguous truth value
        (dict(record=None), "record must be one of"),
    ],
)
def test_bad_arguments(kwargs, fragment):
    with pytest.raises(BipedError, match=fragment):
        simulate("p0", **kwargs)


def test_trajectory_round_trips_through_npz(tmp_path, p0):
    p0.save(tmp_path / "t.npz")
    back = Trajectory.load(tmp_path / "t.npz")
    assert back.summary == p0.summary and back.info == p0.info
    assert np.array_equal(back.qpos, p0.qpos)


def test_restart_from_an_exchange_state_is_bit_identical(walker):
    state = walker.exchange_states[3]
    rest = simulate("walker", duration=5.5 - state.time, start=state)
    i = int(np.searchsorted(walker.time, state.time - 1e-9))
    assert walker.time[i] == state.time
    assert np.array_equal(rest.qpos, walker.qpos[i : i + len(rest.time)])
    assert rest.summary["steps"] == walker.summary["steps"] - 4
    assert rest.summary["distance_m"] == pytest.approx(walker.summary["distance_m"] - walker.support_ankle_x[i])


def test_exchange_states_are_the_poincare_section(walker):
    states = walker.exchange_states
    assert len(states) == walker.summary["steps"]
    for s in states:
        assert s.controller.state.phase.name in ("LOADING", "BALANCE")  # just after the exchange
    supports = [s.controller.state.support for s in states]
    assert all(a != b for a, b in zip(supports, supports[1:]))  # the legs alternate


def test_stop_after_steps():
    traj = simulate("walker", stop_after_steps=2)
    s, period = traj.summary, traj.info["control_period_s"]
    assert s["steps"] == 2 and not s["fell"] and s["fall_reason"] is None
    assert len(traj.exchange_states) == 2
    assert traj.final_state.time == traj.exchange_states[-1].time
    # it stops at the first tick after the second exchange: the ticks run, each one control period, are
    # the balance time (not the 5.5 s asked for), and the speed is over that time
    assert s["duration_s"] == 5.5
    assert s["balance_time_s"] == pytest.approx(len(traj.time) * period, abs=1e-12)
    assert s["balance_time_s"] == pytest.approx(traj.final_state.time, abs=1e-12) and s["balance_time_s"] < 1.5
    assert s["mean_speed_mps"] == pytest.approx(s["distance_m"] / s["balance_time_s"], rel=1e-12)
    assert s["energy_J"] == traj.work[-1]
    # from the first exchange, one more step ends at the same tick, and counts from its start
    first = traj.exchange_states[0]
    rest = simulate("walker", start=first, stop_after_steps=1)
    assert rest.summary["steps"] == 1 and rest.final_state.time == traj.final_state.time
    assert rest.summary["balance_time_s"] == pytest.approx(traj.final_state.time - first.time, abs=1e-12)
    assert len(rest.time) == round((traj.final_state.time - first.time) / period)
    with pytest.raises(BipedError, match="stop_after_steps"):
        simulate("walker", stop_after_steps=0)


_P0 = load_gains("p0")
#: Gains that no sane optimiser proposes but a bracket expansion or a hand-edited file can.
EXTREME_GAINS = {
    # eq. (5) with a setpoint near the float range: kp3 e = +inf, ki3 integral = -inf, NaN torque
    "setpoint at the float range": _P0.replace(theta_sp3=1e308, ki3=-1e3),
    "huge proportional and speed gains": _P0.replace(kp1=1e12, ka1=1e12, kw1=1e12, kw2=1e12, kp2=1e12, kp3=1e12),
    "negative gains": _P0.replace(ka1=-_P0.ka1, kw1=-5.0, kp2=-_P0.kp2, kp3=-_P0.kp3, kpo=-_P0.kpo),
    "every gain -1e300": Gains.from_vector([-1e300] * 13),
}


@pytest.mark.parametrize("name", EXTREME_GAINS)
def test_extreme_gains_give_a_finite_summary_and_trajectory(name):
    traj = simulate(EXTREME_GAINS[name])
    s = traj.summary
    json.dumps(s, allow_nan=False)  # what walk --json and the journal do
    for key in ("distance_m", "balance_time_s", "energy_J", "mean_speed_mps"):
        assert math.isfinite(s[key]), key
    assert s["cost_of_transport"] is None or math.isfinite(s["cost_of_transport"])
    assert 0.0 <= s["balance_time_s"] <= s["duration_s"]
    for field in ("time", "qpos", "qvel", "torque", "work", "support_ankle_x"):
        assert np.isfinite(getattr(traj, field)).all(), field
    assert len(traj.time) >= 1  # the pose it fell or diverged in is there to draw


def test_a_nan_torque_is_a_divergence_at_its_tick():
    traj = simulate(EXTREME_GAINS["setpoint at the float range"])
    s = traj.summary
    assert s["fell"] and s["fall_reason"] == "diverged"
    assert "torques are not finite at 0.000 s" in traj.info["divergence"]
    assert traj.info["divergence_kind"] == "torques"  # what biped walk's error line decides its fix by
    assert s["balance_time_s"] == 0.0 and s["energy_J"] == 0.0 and s["steps"] == 0
    assert traj.torque.tolist() == [[0.0, 0.0, 0.0, 0.0]]  # recorded at zero torque, never handed to MuJoCo
    assert not traj.info["mujoco_warnings"]  # MuJoCo never saw a NaN control
    assert simulate("p0").info["divergence"] is None and simulate("p0").info["divergence_kind"] is None



def _numbers(table, prefix=""):
    for key, value in table.items():
        if isinstance(value, dict):
            yield from _numbers(value, f"{prefix}{key}.")
        elif isinstance(value, float):
            yield f"{prefix}{key}", value


@pytest.mark.parametrize("field, audit_key", [("thigh_mass", "mechanical_energy_change_J"), ("hip_damping", "damping_J")])
def test_an_energy_audit_beyond_the_float_range_is_a_divergence_with_a_finite_summary(field, audit_key):
    """A thigh of 1e308 kg has an infinite potential energy (inf - inf: a NaN change), a damping of 1e308 an infinite
    dissipation: the walk's state stays finite, so only the audit overflowed, and biped walk --json then raised
    ValueError (NaN is not JSON) with a traceback."""
    import warnings

    spec = dataclasses.replace(RobotSpec(), **{field: 1e308})
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # numpy's overflow warnings are not the user's business
        traj = simulate("p0", spec=spec, duration=0.3)
    s = traj.summary
    assert s["fell"] and s["fall_reason"] == "diverged"
    assert all(math.isfinite(v) for _, v in _numbers(s)), dict(_numbers(s))
    assert f"energy_audit.{audit_key}" in traj.info["divergence"] and "not finite, reported as 0" in traj.info["divergence"]
    assert s["energy_audit"][audit_key] == 0.0
    assert traj.info["divergence_kind"] == "mujoco"  # the first thing that went wrong: MuJoCo warned of the state
    json.dumps(s, allow_nan=False)  # what biped walk --json prints

def test_a_push_outside_the_episode_is_refused(walker):
    state = walker.exchange_states[3]  # the episode's clock starts at state.time
    with pytest.raises(BipedError, match="comes before the episode starts"):
        simulate("walker", duration=1.0, start=state, push=(state.time - 0.5, 1.0))
    with pytest.raises(BipedError, match="comes after the episode ends"):
        simulate("walker", duration=1.0, start=state, push=(state.time + 1.01, 1.0))
    simulate("walker", duration=1.0, start=state, push=(state.time + 0.5, 1.0))  # inside: fine


@pytest.mark.parametrize("duration", [1e-9, 0.0029])
def test_an_episode_shorter_than_one_control_period_is_refused(duration):
    with pytest.raises(BipedError, match="shorter than one control period"):
        simulate("p0", duration=duration)


def _momentum_x(spec: RobotSpec, qpos: np.ndarray, qvel: np.ndarray) -> np.ndarray:
    """The whole robot's forward momentum (N s) at each row: total mass x COM velocity, from MuJoCo."""
    model = build_model(spec)
    data = mujoco.MjData(model)
    torso = model.body("torso").id  # the root: its subtree is the whole robot
    out = []
    for q, v in zip(qpos, qvel):
        data.qpos[:], data.qvel[:] = q, v
        mujoco.mj_forward(model, data)
        mujoco.mj_subtreeVel(model, data)
        out.append(model.body_subtreemass[torso] * data.subtree_linvel[torso, 0])
    return np.array(out)


@pytest.mark.parametrize("impulse", [3.0, -2.0])
def test_a_push_changes_the_robots_momentum_by_its_impulse(impulse):
    """Newton: over the tick of the push the robot's momentum changes by the impulse, and only then.

    On a frictionless floor (friction 1e-9) the push is the only horizontal
    force, so the momentum change over the push's tick, less the unpushed
    twin's, is the impulse.  What remains is the integrator's: MuJoCo's
    semi-implicit step conserves momentum only to first order when a 1000 N
    force acts over three steps; measured 0.13-0.15 % of the impulse.  The
    tolerance, 1 %, is seven times that and 200 times smaller than a push
    three times too strong.
    """
    spec = dataclasses.replace(RobotSpec(), friction=1e-9)
    at = 1.0  # s, inside the tick from 0.999 s
    plain = simulate("walker", spec=spec, duration=1.2)
    pushed = simulate("walker", spec=spec, duration=1.2, push=(at, impulse))
    k = int(np.searchsorted(pushed.time, at, side="right")) - 1  # the tick that contains the push
    assert pushed.time[k] <= at < pushed.time[k + 1]
    rows = slice(k - 1, k + 3)  # the ticks before, of and after the push
    dp_pushed = np.diff(_momentum_x(spec, pushed.qpos[rows], pushed.qvel[rows]))
    dp_plain = np.diff(_momentum_x(spec, plain.qpos[rows], plain.qvel[rows]))
    before, during, after = dp_pushed - dp_plain
    assert during == pytest.approx(impulse, rel=0.01)
    assert before == 0.0  # identical up to the push
    assert abs(dp_pushed[2]) < 0.01 * abs(impulse)  # nothing pushes once its tick is over


def test_a_trajectory_file_is_read_only_if_it_is_one(tmp_path, p0):
    import os
    import zipfile

    from biped.inputs import MAX_TRAJECTORY_BYTES

    os.mkfifo(tmp_path / "fifo.npz")
    with pytest.raises(BipedError, match="is a FIFO"):
        Trajectory.load(tmp_path / "fifo.npz")
    (tmp_path / "text.npz").write_text("not a zip")
    with pytest.raises(BipedError, match="is not an array file written by biped"):
        Trajectory.load(tmp_path / "text.npz")
    # a small file that would unpack to more than the limit (a zip bomb) is refused before unpacking
    n = MAX_TRAJECTORY_BYTES // 8 + 1  # float64s: just past the bound
    with zipfile.ZipFile(tmp_path / "bomb.npz", "w", compression=zipfile.ZIP_DEFLATED) as archive:
        with archive.open("time.npy", "w", force_zip64=True) as member:
            np.lib.format.write_array_header_1_0(member, {"descr": "<f8", "fortran_order": False, "shape": (n,)})
            chunk = bytes(1 << 20)
            for _ in range(MAX_TRAJECTORY_BYTES // len(chunk) + 1):
                member.write(chunk)
    assert (tmp_path / "bomb.npz").stat().st_size < MAX_TRAJECTORY_BYTES // 100
    with pytest.raises(BipedError, match="declares shape .* more than the file holds or the 256 MiB allowed"):
        Trajectory.load(tmp_path / "bomb.npz")


def test_api_refuses_wrong_config_types_and_a_bad_start_state_in_one_line():
    import math

    from biped.errors import BipedError

    for kwargs in ({"spec": {}}, {"controller": {}}, {"initial": {}}):
        with pytest.raises(BipedError, match=r"must be a \w+ or None, got dict"):
            simulate("walker", duration=0.1, **kwargs)
    state = simulate("walker", duration=0.3).final_state
    with pytest.raises(BipedError, match="time must be finite"):
        simulate("walker", duration=0.1, start=state.replace(time=math.nan))


def test_a_fall_within_a_tenth_of_a_second_reports_no_speed_and_plain_numbers():
    from biped.sim.simulate import MIN_SPEED_TIME
    from biped.sim.initial import MAX_START_SPEED, InitialCondition

    traj = simulate("walker", duration=1.0, initial=InitialCondition(speed=MAX_START_SPEED))  # thrown: falls at once
    s = traj.summary
    assert s["fell"] and s["balance_time_s"] < MIN_SPEED_TIME  # it leaves the ground within 0.06 s
    assert s["mean_speed_mps"] == 0.0 and s["distance_m"] != 0.0
    longer = simulate("p0", duration=3.0).summary  # falls after 1.5 s: its speed is distance over time
    assert longer["fell"] and longer["mean_speed_mps"] == longer["distance_m"] / longer["balance_time_s"]
    assert all(type(v) in (int, float, bool, str, type(None), list, dict) for v in s.values())
    assert type(s["distance_m"]) is float and type(s["steps"]) is int


def test_a_walk_of_exactly_a_tenth_of_a_second_reports_its_speed():
    """MIN_SPEED_TIME is the shortest balance time that has a speed, that time itself included."""
    from biped.sim.simulate import MIN_SPEED_TIME

    s = simulate("walker", duration=MIN_SPEED_TIME).summary
    assert not s["fell"] and s["balance_time_s"] == MIN_SPEED_TIME and s["distance_m"] != 0.0
    assert s["mean_speed_mps"] == s["distance_m"] / MIN_SPEED_TIME


def test_the_mean_torso_pitch_is_the_torsos_not_the_thighs(walker):
    s = walker.summary
    assert s["mean_abs_torso_pitch_rad"] == pytest.approx(np.abs(walker.torso_pitch).mean(), rel=1e-12)
    assert abs(np.abs(walker.thigh).mean() - s["mean_abs_torso_pitch_rad"]) > 0.01  # the thighs' angles differ


def test_a_restarted_walk_counts_its_ankle_x_from_its_own_start(walker):
    state = walker.exchange_states[3]
    rest = simulate("walker", duration=1.0, start=state)
    i = int(np.searchsorted(walker.time, state.time - 1e-9))
    assert abs(walker.support_ankle_x[i]) > 1.0  # four steps on: far from the walk's start
    assert rest.support_ankle_x[0] == pytest.approx(0.0, abs=1e-12)
    n = len(rest.time)
    assert np.allclose(rest.support_ankle_x, walker.support_ankle_x[i : i + n] - walker.support_ankle_x[i], atol=1e-12)


def test_an_exchange_on_the_last_tick_is_a_section_but_calls_no_hook(walker):
    """The state after an exchange at the episode's end is kept, but nothing ticks after it to modulate."""
    from biped.control.modulation import Modulator

    class Count(Modulator):
        exchanges = 0

        def at_exchange(self, section, params):
            self.exchanges += 1

    period = walker.info["control_period_s"]
    state = walker.exchange_states[1]
    count = Count()
    traj = simulate("walker", duration=state.time, modulators=count)  # its last tick starts the section
    assert round(state.time / period) == len(traj.time)
    assert len(traj.exchange_states) == 2 and traj.exchange_states[-1].time == state.time
    assert count.exchanges == 1


def test_the_info_keeps_the_first_five_mujoco_warnings():
    import mujoco

    from biped.control.modulation import Modulator

    class Warn(Modulator):  # MuJoCo's warning handler, called as MuJoCo would: seven messages
        def at_tick(self, tick, time, params):
            if tick == 0:
                for k in range(7):
                    mujoco.get_mju_user_warning()(f"warning {k}")

    traj = simulate("walker", duration=0.1, modulators=Warn())
    assert traj.info["mujoco_warnings"] == [f"warning {k}" for k in range(5)]
