"""Modulators (biped.control.modulation): the hooks of simulate and the viewer's episode."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

import biped
from biped.control.config import ControllerConfig
from biped.control.controller import controller_params
from biped.control.gains import load_gain_set
from biped.control.layout import PARAMS
from biped.control.modulation import Chain, Modulator, OffsetModulator, chain, param_indices
from biped.errors import BipedError
from biped.robot.spec import RobotSpec
from biped.sim.section import COORDINATES, section_point
from biped.viewer.episode import LiveEpisode


def nominal_params(name):
    gain_set = load_gain_set(name)
    config = ControllerConfig.from_mapping(gain_set.settings.get("controller", {}))
    spec = RobotSpec.from_mapping(gain_set.settings.get("robot", {}))
    return np.array(controller_params(gain_set.gains, config, spec), dtype=float)


class Recorder(Modulator):
    """Records every call (and the params it saw), changes nothing."""

    def __init__(self):
        self.calls = []

    def reset(self, params0):
        self.calls.append(("reset", params0.copy()))

    def at_exchange(self, section, params):
        self.calls.append(("exchange", section.copy()))

    def at_tick(self, tick, time, params):
        self.calls.append(("tick", tick, time))


class Shift(OffsetModulator):
    """Moves its entries by ``per_step`` times the exchanges so far."""

    def __init__(self, names, per_step):
        super().__init__(names)
        self.per_step = np.asarray(per_step, dtype=float)
        self.count = 0

    def reset(self, params0):
        super().reset(params0)
        self.count = 0

    def at_exchange(self, section, params):
        self.count += 1
        self.apply(params, self.count * self.per_step)


class ParamsSpy(Modulator):
    """Keeps a copy of the params array at every tick (run after the modulators it watches)."""

    def __init__(self):
        self.rows = []

    def at_tick(self, tick, time, params):
        self.rows.append(params.copy())


def test_no_op_modulator_is_bit_identical():
    plain = biped.simulate("walker", duration=3.0)
    hooked = biped.simulate("walker", duration=3.0, modulators=[Modulator(), Chain([Modulator()])])
    assert np.array_equal(plain.qpos, hooked.qpos) and np.array_equal(plain.torque, hooked.torque)
    assert plain.summary == hooked.summary


def test_hooks_are_called_at_every_tick_and_exchange_with_the_section_point():
    rec = Recorder()
    traj = biped.simulate("walker", duration=3.0, modulators=rec)
    kinds = [c[0] for c in rec.calls]
    assert kinds[0] == "reset" and kinds.count("tick") == traj.time.size
    assert np.array_equal(rec.calls[0][1], nominal_params("walker"))
    sections = [c[1] for c in rec.calls if c[0] == "exchange"]
    assert len(sections) == len(traj.exchange_states) > 0
    for got, state in zip(sections, traj.exchange_states):
        assert got.shape == (len(COORDINATES),) and np.array_equal(got, section_point(state))
    ticks = [c for c in rec.calls if c[0] == "tick"]
    assert [c[1] for c in ticks] == list(range(traj.time.size))
    assert np.array_equal([c[2] for c in ticks], traj.time)
    # the exchange hook comes right before the tick that starts at the section's time
    first = kinds.index("exchange")
    assert kinds[first + 1] == "tick" and rec.calls[first + 1][2] == traj.exchange_states[0].time


def test_offset_modulator_moves_exactly_its_entries_and_composes_additively():
    names = ("theta_sp2", "kpo")
    a, b = Shift(names, [0.01, 0.5]), Shift(("theta_sp2",), [-0.004])
    spy = ParamsSpy()
    traj = biped.simulate("walker", duration=3.0, modulators=[a, b, spy])
    nominal = nominal_params("walker")
    rows = np.array(spy.rows)
    starts = [np.searchsorted(traj.time, st.time) for st in traj.exchange_states]
    assert len(starts) >= 2
    steps = np.searchsorted(starts, np.arange(traj.time.size), side="right")  # exchanges before each tick
    i_sp2, i_po = getattr(PARAMS.at, "theta_sp2"), getattr(PARAMS.at, "kpo")
    expected = np.tile(nominal, (rows.shape[0], 1))
    expected[:, i_sp2] += steps * 0.01 + steps * -0.004
    expected[:, i_po] += steps * 0.5
    assert np.allclose(rows, expected, rtol=0, atol=1e-12)
    others = np.ones(PARAMS.size, bool)
    others[[i_sp2, i_po]] = False
    assert np.array_equal(rows[:, others], np.tile(nominal[others], (rows.shape[0], 1)))
    # the walk differs from the plain one after the first exchange, not before
    plain = biped.simulate("walker", duration=3.0)
    first = starts[0]
    assert np.array_equal(plain.qpos[: first + 1], traj.qpos[: first + 1])
    n = min(plain.qpos.shape[0], traj.qpos.shape[0])
    assert not np.array_equal(plain.qpos[:n], traj.qpos[:n])


def test_live_episode_calls_the_hooks_as_simulate_does():
    a, spy = Shift(("theta_sp2",), [0.01]), ParamsSpy()
    traj = biped.simulate("walker", duration=2.0, modulators=[a, spy])
    b, live_spy = Shift(("theta_sp2",), [0.01]), ParamsSpy()
    episode = LiveEpisode("walker", modulators=[b, live_spy])
    rows = []
    for _ in range(len(traj.time)):
        episode.tick()
        rows.append(episode.tick_qpos.copy())
    assert np.array_equal(np.array(rows), traj.qpos)
    assert np.array_equal(np.array(live_spy.rows), np.array(spy.rows))
    episode.reset()  # starts over from the nominal parameters
    assert b.count == 0 and np.array_equal(episode._params, episode._params0)


def test_chain_flattens_skips_none_and_refuses_other_objects():
    m1, m2 = Modulator(), Modulator()
    assert chain() is None and chain(None, []) is None
    assert chain(m1, [m2], Chain([m1])).modulators == (m1, m2, m1)
    with pytest.raises(BipedError, match="a modulator must be a biped.control.modulation.Modulator, got int"):
        chain([3])
    offsets = OffsetModulator(["kpo"])
    assert repr(chain(m1, offsets)) == f"Chain([{m1!r}, {offsets!r}])"  # what a failing test or a debugger shows


def test_param_indices_name_the_unknown_parameter():
    assert list(param_indices(("kp1", "kpo"))) == [0, 12]
    with pytest.raises(BipedError, match="unknown controller parameter 'theta_sp9'; the parameters are kp1, "):
        param_indices(["theta_sp9"])


def test_modulators_pickle():
    m = Shift(("theta_sp2",), [0.01])
    again = pickle.loads(pickle.dumps(chain(m, Modulator())))
    assert again.modulators[0].names == ("theta_sp2",) and np.array_equal(again.modulators[0].per_step, [0.01])


@pytest.mark.parametrize("modulators", [5, 2.5, "speed"])
def test_modulators_that_are_not_modulators_are_one_line(modulators):
    with pytest.raises(biped.BipedError) as info:
        biped.simulate("p0", duration=0.1, modulators=modulators)
    assert str(info.value).startswith("modulators must be a biped.control.modulation.Modulator, a sequence of them or None")
