import itertools

import numpy as np
import pytest

from biped.control import tick as T
from biped.control.config import ControllerConfig
from biped.control.controller import controller_params
from biped.control.fsm import BALANCE, FALLEN, LOADING, RELEASE, Events, FsmState, LegMode, Phase, next_phase, transition
from biped.control.gains import load_gains
from biped.robot.spec import RobotSpec


def test_a_full_step_cycle():
    s = FsmState(support="right", phase=Phase.BALANCE)
    assert (s.leg_mode("right"), s.leg_mode("left")) == (LegMode.BALANCE, LegMode.SWING)
    s = transition(s, Events(swing_leg_ready=True))
    assert s.phase == Phase.RELEASE and s.leg_mode("right") == LegMode.RELEASED
    s = transition(s, Events(support_exchange=True))
    assert (s.support, s.phase, s.steps) == ("left", Phase.LOADING, 1)
    assert (s.leg_mode("left"), s.leg_mode("right")) == (LegMode.LANDING, LegMode.PUSH_OFF)
    s = transition(s, Events(support_ready=True))
    assert s.phase == Phase.BALANCE and s.leg_mode("right") == LegMode.SWING


def test_the_swing_leg_is_the_other_one_and_no_event_is_the_default():
    assert FsmState(support="right").swing == "left" and FsmState(support="left").swing == "right"
    assert Events() == Events(False, False, False, False)
    for phase in (Phase.LOADING, Phase.BALANCE, Phase.RELEASE):  # no event: no transition
        s = FsmState(support="left", phase=phase, steps=2)
        assert transition(s, Events()) == s
    s = FsmState(phase=Phase.BALANCE)  # flat and vertical again is no reason to release
    assert transition(s, Events(support_ready=True)) == s


def test_no_exchange_while_loading():
    s = FsmState(support="left", phase=Phase.LOADING, steps=3)
    assert transition(s, Events(support_exchange=True)) == s


def test_exchange_from_balance_without_release():
    s = transition(FsmState(), Events(support_exchange=True))
    assert (s.support, s.steps) == ("left", 1)


def test_falling_is_terminal():
    s = transition(FsmState(), Events(falling=True))
    assert s.phase == Phase.FALLEN
    assert s.leg_mode("right") == s.leg_mode("left") == LegMode.FALLEN
    assert transition(s, Events(support_exchange=True, support_ready=True)) == s


def test_transition_is_pure():
    s = FsmState()
    transition(s, Events(support_exchange=True))
    assert s == FsmState()


# --- every event in every phase ---------------------------------------------------------------


EVENTS = ("exchange", "ready", "swing_ready", "falling")
# The paper's Fig. 2, one event at a time: the phase each event leads to from each phase
# ("swap": Support Exchange, the other leg supports and a step is counted; None: no change).
FIG2 = {
    LOADING: {"exchange": None, "ready": BALANCE, "swing_ready": None, "falling": FALLEN},
    BALANCE: {"exchange": "swap", "ready": None, "swing_ready": RELEASE, "falling": FALLEN},
    RELEASE: {"exchange": "swap", "ready": None, "swing_ready": None, "falling": FALLEN},
    FALLEN: {"exchange": None, "ready": None, "swing_ready": None, "falling": None},
}
PRIORITY = ("falling", "exchange", "ready", "swing_ready")  # at most one transition per tick: the first wins
ALL_EVENT_SETS = [frozenset(c) for n in range(5) for c in itertools.combinations(EVENTS, n)]


def expected_transition(phase: int, support: int, steps: int, events: frozenset) -> tuple[int, int, int]:
    for event in PRIORITY:
        if event in events and FIG2[phase][event] is not None:
            target = FIG2[phase][event]
            return (LOADING, 1 - support, steps + 1) if target == "swap" else (target, support, steps)
    return phase, support, steps


def _label(phase, support, events):
    return f"{['LOADING', 'BALANCE', 'RELEASE', 'FALLEN'][phase]} on {'right' if support == 0 else 'left'} with {sorted(events)}"


@pytest.mark.parametrize("phase", [LOADING, BALANCE, RELEASE, FALLEN])
@pytest.mark.parametrize("support", [0, 1])
def test_next_phase_follows_fig2_for_every_event_set(phase, support):
    for events in ALL_EVENT_SETS:
        flags = {e: e in events for e in EVENTS}
        got = next_phase(phase, support, 7, flags["exchange"], flags["ready"], flags["swing_ready"], flags["falling"])
        assert got == expected_transition(phase, support, 7, events), _label(phase, support, events)


_GAINS = load_gains("p0")
_CONFIG = ControllerConfig()
_SPEC = RobotSpec()


def _tick_inputs(phase: int, support: int, events: frozenset) -> tuple[np.ndarray, np.ndarray]:
    """A measurement and controller memory in which exactly ``events`` are seen by the tick."""
    meas, st = np.zeros(T.MEASUREMENT_SIZE), np.zeros(T.STATE_SIZE)
    sup, swg = (T.M.right, T.M.left) if support == 0 else (T.M.left, T.M.right)
    meas[T.M.com_z] = 0.1 if "falling" in events else _SPEC.standing_torso_com_height  # fall height: 0.46 m
    # the support foot carries 10 N: flat (Support Ready, its leg upright) or on its heel alone
    meas[sup + T.L.heel_force], meas[sup + T.L.toe_force] = (5.0, 5.0) if "ready" in events else (10.0, 0.0)
    swing_force = 100.0 if "exchange" in events else 0.0  # more than the support foot's: Support Exchange
    meas[swg + T.L.heel_force] = meas[swg + T.L.toe_force] = swing_force / 2
    # the swing leg at the gait angle with its knee stretched, or short of it
    meas[swg + T.L.thigh] = _GAINS.theta_sp2 + (0.1 if "swing_ready" in events else -0.1)
    meas[swg + T.L.knee] = 0.0
    st[T.S.support], st[T.S.phase], st[T.S.steps] = support, phase, 7
    st[T.S.force_right if support == 0 else T.S.force_left] = 10.0  # the filter already holds these forces
    st[T.S.force_left if support == 0 else T.S.force_right] = swing_force
    return meas, st


@pytest.mark.parametrize("phase", [LOADING, BALANCE, RELEASE, FALLEN])
@pytest.mark.parametrize("support", [0, 1])
def test_the_control_tick_follows_fig2_for_every_event_set(phase, support):
    p = np.array(controller_params(_GAINS, _CONFIG, _SPEC))
    for events in ALL_EVENT_SETS:
        meas, st = _tick_inputs(phase, support, events)
        T.control_tick(meas, st, p)
        got = (int(st[T.S.phase]), int(st[T.S.support]), int(st[T.S.steps]))
        assert got == expected_transition(phase, support, 7, events), _label(phase, support, events)


def test_the_swing_ankle_integral_restarts_when_the_push_off_foot_starts_swinging():
    p = np.array(controller_params(_GAINS, _CONFIG, _SPEC))
    meas, st = _tick_inputs(LOADING, 0, frozenset({"ready"}))
    meas[T.M.left + T.L.foot] = 0.2  # the new swing foot's pitch
    st[T.S.i_swing_ankle] = 5.0  # left over from the last swing
    T.control_tick(meas, st, p)
    assert st[T.S.phase] == BALANCE
    assert st[T.S.i_swing_ankle] == pytest.approx(-0.2 * _CONFIG.control_period)  # eq. (2) from zero
