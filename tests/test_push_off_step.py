"""The push-off step law (controller.push_off_step): kpo moved at each exchange by the previous step's duration."""

import numpy as np
import pytest

from _controller import gain_set_parts
from biped.control.config import LEARNABLE, ControllerConfig
from biped.control.layout import PARAMS
from biped.control.push_off_step import PushOffStepModulator, push_off_offset, push_off_step_modulator
from biped.control.speed import STRUCTURE
from biped.errors import BipedError
from biped.evaluate.objective import GaitObjective
from biped.sim.section import config_modulators
from biped.sim.config import EpisodeConfig, SimConfig
from biped.sim.simulate import simulate

LAW = dict(gain=-60.0, ref=0.66, limit=8.0)
KPO = PARAMS.names.index("kpo")


def test_the_offset_matches_a_hand_computation_and_its_bounds():
    assert push_off_offset(0.76, 14.0, **LAW) == pytest.approx(-6.0, abs=1e-12)  # 0.1 s slow: -60 x 0.1
    assert push_off_offset(0.56, 14.0, **LAW) == pytest.approx(6.0, abs=1e-12)  # 0.1 s quick: a harder push
    assert push_off_offset(0.90, 14.0, **LAW) == -8.0  # -14.4, held at the limit
    assert push_off_offset(0.40, 14.0, **LAW) == 8.0
    assert push_off_offset(0.76, 5.0, **LAW) == -5.0  # kpo never below 0
    assert push_off_offset(0.66, 14.0, **LAW) == 0.0


def test_the_floor_below_one_n_m_per_rad_and_for_a_negative_kpo():
    """The floor is -kpo to the last N m/rad (a kpo under 1 is floored at its own value), 0 for kpo <= 0."""
    assert push_off_offset(0.90, 0.5, **LAW) == -0.5  # -8 at the limit, floored at -0.5: kpo_eff = 0
    assert push_off_offset(0.90, 0.0, **LAW) == 0.0  # kpo 0: no softer push-off than none
    assert push_off_offset(0.90, -3.0, **LAW) == 0.0  # a negative kpo is never pushed further down
    assert push_off_offset(0.40, -3.0, **LAW) == 8.0  # and a harder push still applies


def test_the_modulator_moves_kpo_by_the_step_that_just_ended_from_the_second_exchange_on():
    params0 = np.arange(PARAMS.size, dtype=float) * 0.37 + 0.11
    params0[KPO] = 14.0  # N m/rad, about robust-floor-start's
    params = params0.copy()
    m = PushOffStepModulator(**LAW)
    m.reset(params0)
    m.at_tick(0, 0.0, params)
    section = np.zeros(22)
    m.at_exchange(section, params)  # the first exchange: no step before it is known
    m.at_tick(100, 0.30, params)
    assert np.array_equal(params, params0)
    m.at_tick(101, 0.303, params)
    m.at_exchange(section, params)
    m.at_tick(353, 1.06, params)  # a 0.76 s step
    assert params[KPO] == pytest.approx(params0[KPO] - 6.0, abs=1e-12)
    assert np.array_equal(np.delete(params, KPO), np.delete(params0, KPO))
    m.at_exchange(section, params)
    m.at_tick(533, 1.60, params)  # a 0.54 s step: +7.2, from kpo itself, not from the last offset
    assert params[KPO] == pytest.approx(params0[KPO] + 7.2, abs=1e-12)
    assert m.durations == pytest.approx([0.76, 0.54], abs=1e-12)
    m.reset(params0)
    assert m.durations == [] and m.last is None


def test_the_floor_is_kpo_itself_after_an_offset_and_a_fresh_modulator_knows_no_step():
    """Two slow steps in a row: the second's -8 (the limit) is bounded by kpo 14 itself (14 - 8 = 6), not by
    the 8 the first offset left in params; and a modulator never reset sees no step before its first exchange."""
    params0 = np.zeros(PARAMS.size)
    params0[KPO] = 14.0
    params = params0.copy()
    m = PushOffStepModulator(**LAW)
    m.reset(params0)
    for tick, time in ((100, 0.30), (353, 1.06), (653, 1.96)):  # steps of 0.76 s (-6) and 0.90 s (-8)
        m.at_exchange(np.zeros(22), params)
        m.at_tick(tick, time, params)
    assert params[KPO] == pytest.approx(6.0, abs=1e-12)
    fresh, params = PushOffStepModulator(**LAW), params0.copy()
    fresh.at_tick(0, 0.0, params)  # a tick before any exchange: nothing is pending
    assert fresh.last is None and np.array_equal(params, params0)
    fresh.at_exchange(np.zeros(22), params)
    fresh.at_tick(100, 0.30, params)  # the first exchange: still no step before it
    assert fresh.durations == [] and fresh.last == 0.30 and np.array_equal(params, params0)


def test_off_is_no_modulator_and_leaves_the_fields_out_of_the_table():
    config = ControllerConfig()
    assert push_off_step_modulator(config) is None
    assert not any(k.startswith("push_off_step") for k in config.to_dict())
    on = ControllerConfig(push_off_step="duration", push_off_step_gain=-60.0)
    assert on.to_dict()["push_off_step_gain"] == -60.0 and on.to_dict()["push_off_step_limit"] == 8.0
    assert "push_off_step" in STRUCTURE


@pytest.mark.parametrize("bad, message", [
    (dict(push_off_step="length"), "controller.push_off_step must be 'off' or 'duration', got 'length'"),
    (dict(push_off_step_ref=0.0), "controller.push_off_step_ref must be > 0, got 0"),
    (dict(push_off_step_limit=-1.0), "controller.push_off_step_limit must be > 0, got -1"),
    (dict(push_off_step_gain=float("inf")), "controller.push_off_step_gain must be finite"),
])  # fmt: skip
def test_bad_values_are_one_line_errors(bad, message):
    with pytest.raises(BipedError, match=message.replace("(", r"\(").replace(")", r"\)")) as info:
        ControllerConfig(**bad)
    assert "\n" not in str(info.value)


def test_a_walk_with_the_law_on_feeds_back_its_own_step_durations():
    gains, config, spec = gain_set_parts("robust-floor-start")
    off = simulate(gains, controller=config, spec=spec, duration=3.0, record="full")
    zero = simulate(gains, controller=ControllerConfig(**{**config.to_dict(), "push_off_step": "duration"}),
                    spec=spec, duration=3.0, record="full")  # fmt: skip
    assert np.array_equal(off.qpos, zero.qpos) and np.array_equal(off.torque, zero.torque)  # gain 0: the same bits
    on_config = ControllerConfig(**{**config.to_dict(), "push_off_step": "duration", "push_off_step_gain": -60.0})
    chained = config_modulators(on_config, spec).chain
    law = next(m for m in chained.modulators if isinstance(m, PushOffStepModulator))
    on = simulate(gains, controller=on_config, spec=spec, duration=3.0, record="full", modulators=None)
    # the exchanges' times, from the trajectory: the law saw each step between two of them
    times = np.array([s.time for s in on.exchange_states])
    assert len(times) >= 4
    mine = PushOffStepModulator(**LAW)
    by_hand = simulate(gains, controller=config, spec=spec, duration=3.0, record="full", modulators=mine)
    assert np.array_equal(by_hand.qpos, on.qpos)  # the config's law is this modulator
    assert mine.durations == pytest.approx(np.diff(times), abs=1e-9)
    assert not np.array_equal(on.qpos, off.qpos)
    assert law.gain == -60.0


def test_the_gain_is_learnable_and_a_candidates_value_is_the_one_the_law_applies():
    """GaitObjective puts the vector's last entry into the config the modulator is built from, per candidate."""
    assert "push_off_step_gain" in LEARNABLE and "push_off_step_ref" not in LEARNABLE
    gains, config, spec = gain_set_parts("robust-floor-start", push_off_step="duration")
    sim = SimConfig(robot=spec, controller=config, episode=EpisodeConfig(duration=3.0))
    objective = GaitObjective(sim=sim, variables=("push_off_step_gain",))
    assert objective.names[-1] == "push_off_step_gain"
    for value in (0.0, -60.0):
        record = objective(np.append(gains.to_vector(), value))
        walk = simulate(gains, controller=ControllerConfig(**{**config.to_dict(), "push_off_step_gain": value}),
                        spec=spec, duration=3.0)  # fmt: skip
        assert record["summary"]["distance_m"] == walk.summary["distance_m"]
    zero, sixty = (objective(np.append(gains.to_vector(), v))["summary"]["distance_m"] for v in (0.0, -60.0))
    assert zero != sixty  # the value learned is the value walked
