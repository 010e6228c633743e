"""The fast start (controller.fast_start): a faster, longer first swing and a softer torso gain for a fast start."""

import dataclasses

import numpy as np
import pytest

from biped.control.config import ControllerConfig
from biped.control.gains import load_gain_set
from biped.control.layout import PARAMS
from biped.control.start_phase import FAST_NAMES, FastStartModulator, fast_start_modulator, fast_start_offsets
from biped.experiments.config import ExperimentConfig
from biped.sim.simulate import simulate
from tests._controller import assert_left_out_while_off, assert_one_line_config_error

LAW = dict(ref=0.75, omega=30.0, gait=0.8, kp3=-60.0)


def test_the_law_matches_a_hand_computation_and_is_zero_at_and_below_the_reference():
    # 1.2 m/s: 0.45 m/s above 0.75
    assert fast_start_offsets(1.2, **LAW) == pytest.approx((30.0 * 0.45, 0.8 * 0.45, -60.0 * 0.45), abs=1e-12)
    assert fast_start_offsets(0.75, **LAW) == (0.0, 0.0, 0.0)
    assert fast_start_offsets(0.3, **LAW) == (0.0, 0.0, 0.0)


def test_the_modulator_holds_the_first_ticks_offsets_for_its_duration_then_restores_the_bits():
    params0 = np.arange(PARAMS.size, dtype=float) * 0.37 + 0.11
    params = params0.copy()
    m = FastStartModulator(duration=0.3, **LAW)
    qvel = np.array([1.0, 0.0, 0.0])
    m.bind(qvel)
    m.reset(params0)
    index = [PARAMS.names.index(n) for n in FAST_NAMES]
    m.at_tick(0, 0.0, params)
    qvel[0] = 2.0  # only the first tick's speed counts
    m.at_tick(99, 0.297, params)
    assert params[index] == pytest.approx(params0[index] + np.array([7.5, 0.2, -15.0]), abs=1e-12)
    m.at_tick(100, 0.3, params)
    assert np.array_equal(params, params0)


def test_config_left_out_while_off_and_one_line_errors():
    assert fast_start_modulator(ControllerConfig()) is None
    assert_left_out_while_off("fast_start", dict(fast_start="speed", fast_start_ref=0.75, fast_start_duration=0.3,
                                                 fast_start_omega=30.0, fast_start_gait=0.8, fast_start_kp3=-60.0))
    assert_one_line_config_error({"fast_start": "on"}, "controller.fast_start must be 'off' or 'speed', got 'on'")
    assert_one_line_config_error({"fast_start": "speed", "fast_start_duration": 0.0},
                                 "controller.fast_start_duration must be > 0, got 0")
    assert_one_line_config_error({"fast_start": "speed", "fast_start_kp3": "soft"}, "controller.fast_start_kp3")


def _upright_f(**controller):
    gain_set = load_gain_set("upright-f")
    sim = ExperimentConfig.load(None, base=gain_set.settings).sim
    return gain_set.gains, sim.robot, dataclasses.replace(sim.controller, **controller), sim.initial


def test_at_the_reference_speed_the_walk_is_bit_identical():
    gains, robot, off, initial = _upright_f()
    on = dataclasses.replace(off, fast_start="speed")
    a = simulate(gains, duration=1.0, spec=robot, controller=off, initial=initial)
    b = simulate(gains, duration=1.0, spec=robot, controller=on, initial=initial)
    assert initial.speed == 0.75 and np.array_equal(a.qpos, b.qpos) and np.array_equal(a.torque, b.torque)


def test_upright_f_starts_from_1_m_s_only_with_the_fast_start():
    """upright-f falls within 0.5 s of a 1.0 m/s start (its swing leg does not get ahead); with the fast start's
    defaults it walks (research/upright_g/fast_start_fine.json: every 0.025 m/s in 0.2-1.2 m/s for 20 s)."""
    gains, robot, off, initial = _upright_f()
    start = dataclasses.replace(initial, speed=1.0)
    without = simulate(gains, duration=3.0, spec=robot, controller=off, initial=start, record="fitness")
    with_ = simulate(gains, duration=3.0, spec=robot, controller=dataclasses.replace(off, fast_start="speed"),
                     initial=start, record="fitness")  # fmt: skip
    assert without.summary["fell"] and without.summary["balance_time_s"] < 0.6
    assert not with_.summary["fell"] and with_.summary["steps"] >= 4
