"""The start phase (controller.start_phase): offsets from the start speed for a walk's first seconds."""

import dataclasses

import numpy as np
import pytest

from biped.control.config import ControllerConfig
from biped.control.gains import load_gain_set
from biped.control.layout import PARAMS
from biped.control.start_phase import NAMES, StartPhaseModulator, start_offsets, start_phase_modulator
from biped.errors import BipedError
from biped.experiments.config import ExperimentConfig
from biped.sim.simulate import simulate

LAW = dict(ref=0.75, torso=0.8, gait=1.4, kw2=8.5, kp2=67.0)


def test_the_law_matches_a_hand_computation_on_both_sides_of_the_reference():
    # 1.2 m/s: 0.45 m/s above 0.75; every term moves
    assert start_offsets(1.2, **LAW) == pytest.approx((0.8 * 0.45, 1.4 * 0.45, 8.5 * 0.45, 67.0 * 0.45), abs=1e-12)
    # 0.3 m/s: 0.45 below; only the torso setpoint moves (back)
    assert start_offsets(0.3, **LAW) == pytest.approx((-0.8 * 0.45, 0.0, 0.0, 0.0), abs=1e-12)
    assert start_offsets(0.75, **LAW) == (0.0, 0.0, 0.0, 0.0)


def test_the_modulator_applies_the_offsets_of_the_first_ticks_hip_speed_then_restores_the_bits():
    params0 = np.arange(PARAMS.size, dtype=float) * 0.37 + 0.11
    params = params0.copy()
    m = StartPhaseModulator(duration=0.8, **LAW)
    qvel = np.array([1.1, 0.0, 0.0])
    m.bind(qvel)
    m.reset(params0)
    index = [PARAMS.names.index(n) for n in NAMES]
    m.at_tick(0, 0.0, params)
    qvel[0] = 0.2  # only the first tick's speed counts
    m.at_tick(1, 0.003, params)
    assert params[index] == pytest.approx(params0[index] + np.array(start_offsets(1.1, **LAW)), abs=1e-12)
    m.at_tick(266, 0.798, params)  # still inside the 0.8 s
    assert params[index] == pytest.approx(params0[index] + np.array(start_offsets(1.1, **LAW)), abs=1e-12)
    m.at_tick(267, 0.801, params)
    assert np.array_equal(params, params0)  # bit for bit back


def test_the_offsets_end_at_duration_itself_and_the_fast_start_law_by_hand():
    from biped.control.start_phase import FAST_NAMES, FastStartModulator, fast_start_offsets

    params0 = np.zeros(PARAMS.size)
    params = params0.copy()
    m = StartPhaseModulator(duration=0.75, **LAW)  # 0.75 s: the tick at 0.75 s is exactly the end
    m.bind(np.array([1.1, 0.0, 0.0]))
    m.reset(params0)
    m.at_tick(0, 0.0, params)
    assert not np.array_equal(params, params0)
    m.at_tick(250, 0.75, params)
    assert np.array_equal(params, params0)  # back at the end's own tick
    # 1.0 m/s, 0.25 above the 0.75 reference: 30 x 0.25 rad/s, 0.8 x 0.25 rad, -60 x 0.25 N m/rad
    fast = dict(ref=0.75, omega=30.0, gait=0.8, kp3=-60.0)
    assert fast_start_offsets(1.0, **fast) == pytest.approx((7.5, 0.2, -15.0), abs=1e-12)
    assert fast_start_offsets(0.5, **fast) == (0.0, 0.0, 0.0)  # below the reference: nothing
    f = FastStartModulator(duration=0.3, **fast)
    f.bind(np.array([1.0, 0.0, 0.0]))
    f.reset(params0)
    params = params0.copy()
    f.at_tick(0, 0.0, params)
    assert params[[PARAMS.names.index(n) for n in FAST_NAMES]] == pytest.approx([7.5, 0.2, -15.0], abs=1e-12)


def test_config_checks_and_identity():
    assert start_phase_modulator(ControllerConfig()) is None
    assert not any(k.startswith("start_phase") for k in ControllerConfig().to_dict())  # off: identities unchanged
    on = ControllerConfig(start_phase="speed").to_dict()
    assert on["start_phase"] == "speed" and on["start_phase_kp2"] == 67.0 and on["start_phase_ref"] == 0.75
    with pytest.raises(BipedError, match=r"controller.start_phase must be 'off' or 'speed', got 'on'"):
        ControllerConfig(start_phase="on")
    with pytest.raises(BipedError, match=r"controller.start_phase_duration must be > 0, got 0"):
        ControllerConfig(start_phase="speed", start_phase_duration=0.0)
    with pytest.raises(BipedError, match=r"controller.start_phase_gait"):
        ControllerConfig(start_phase="speed", start_phase_gait=float("nan"))


def _robust_v1(start_phase: str):
    gain_set = load_gain_set("robust-v1")
    sim = ExperimentConfig.load(None, base=gain_set.settings).sim
    return gain_set.gains, sim.robot, dataclasses.replace(sim.controller, start_phase=start_phase), sim.initial


def test_at_the_reference_speed_the_walk_is_bit_identical_and_a_restart_has_no_start_phase():
    gains, robot, off, initial = _robust_v1("off")
    on = dataclasses.replace(off, start_phase="speed")
    a = simulate(gains, duration=1.5, spec=robot, controller=off, initial=initial)
    b = simulate(gains, duration=1.5, spec=robot, controller=on, initial=initial)
    assert initial.speed == 0.75 and np.array_equal(a.qpos, b.qpos) and np.array_equal(a.torque, b.torque)
    fast = dataclasses.replace(initial, speed=1.2)
    walk = simulate(gains, duration=1.5, spec=robot, controller=on, initial=fast)
    start = walk.exchange_states[0]  # inside the start phase's 0.8 s
    c = simulate(gains, duration=0.5, spec=robot, controller=off, start=start)
    d = simulate(gains, duration=0.5, spec=robot, controller=on, start=start)
    assert np.array_equal(c.qpos, d.qpos)


@pytest.mark.parametrize("speed", [0.3, 1.2])
def test_robust_v1_starts_from_0_3_and_1_2_m_s_only_with_the_start_phase(speed):
    gains, robot, off, initial = _robust_v1("off")
    start = dataclasses.replace(initial, speed=speed)
    without = simulate(gains, duration=3.0, spec=robot, controller=off, initial=start, record="fitness")
    with_ = simulate(gains, duration=3.0, spec=robot, controller=dataclasses.replace(off, start_phase="speed"),
                     initial=start, record="fitness")  # fmt: skip
    assert without.summary["fell"] and without.summary["balance_time_s"] < 0.6
    assert not with_.summary["fell"] and with_.summary["steps"] >= 4


def test_the_viewers_episode_walks_the_start_phase_as_simulate_does():
    from biped.viewer.episode import LiveEpisode

    gains, robot, on, initial = _robust_v1("speed")
    fast = dataclasses.replace(initial, speed=1.2)
    traj = simulate(gains, duration=1.0, spec=robot, controller=on, initial=fast)
    episode = LiveEpisode(gains, spec=robot, controller=on, initial=fast)
    rows = []
    for _ in range(len(traj.time)):
        episode.tick()
        rows.append(episode.tick_qpos.copy())
    assert np.array_equal(np.array(rows), traj.qpos)


def test_robust_floor_start_carries_its_fitted_constants_and_starts_where_the_defaults_fall():
    """robust-floor-start's gain file records the start-phase constants fitted for it (not the defaults);
    with them it walks 20 s from 1.0 m/s, where its gains with the default constants fall
    (research/floor_start/fit.py)."""
    gain_set = load_gain_set("robust-floor-start")
    fitted = dict(start_phase="speed", start_phase_ref=0.7, start_phase_duration=0.735, start_phase_torso=0.57,
                  start_phase_gait=0.97, start_phase_kw2=6.25, start_phase_kp2=17.0)  # fmt: skip
    assert {k: gain_set.settings["controller"][k] for k in fitted} == fitted
    sim = ExperimentConfig.load(None, base=gain_set.settings).sim
    assert sim.controller.retraction == "release" and sim.controller.start_phase_kp2 == 17.0
    defaults = ControllerConfig()
    with_defaults = dataclasses.replace(sim.controller, **{k: getattr(defaults, k) for k in fitted if k != "start_phase"})
    start = dataclasses.replace(sim.initial, speed=1.0)
    fitted_walk = simulate(gain_set.gains, duration=20.0, spec=sim.robot, controller=sim.controller, initial=start)
    default_walk = simulate(gain_set.gains, duration=20.0, spec=sim.robot, controller=with_defaults, initial=start)
    assert not fitted_walk.summary["fell"] and fitted_walk.exchange_states[-1].time > 15.0
    assert default_walk.summary["fell"]
