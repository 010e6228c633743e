from biped.control.fsm import Events, FsmState, LegMode, Phase, transition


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
