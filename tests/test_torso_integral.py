"""The opt-in torso integral over the walk (controller.torso_integral): law (5)'s integral not reset at Support Exchange."""

import numpy as np
import pytest

from biped.control.config import ControllerConfig
from biped.control.gains import load_gain_set, load_gains
from biped.errors import BipedError
from biped.robot.spec import RobotSpec
from biped.sim.simulate import simulate

from _controller import assert_the_controller_replays

WALK = ControllerConfig(torso_integral="walk")


def _exchanges(traj):
    return np.flatnonzero(np.diff(traj.support) != 0) + 1


def test_step_is_the_default_and_bit_identical_to_the_paper_law():
    assert ControllerConfig().torso_integral == "step"
    base = simulate("walker", duration=3.0)
    same = simulate("walker", duration=3.0, controller=ControllerConfig(torso_integral="step"))
    assert np.array_equal(base.qpos, same.qpos) and base.summary == same.summary


def test_walk_keeps_the_torso_integral_across_a_support_exchange_and_step_resets_it():
    """The support hip's torque just after an exchange, rebuilt by hand from the pitch record: with
    "step" its integral is one tick of the error, with "walk" the sum over every tick before."""
    g = load_gains("walker")
    dt = ControllerConfig().control_period
    for config, carried in ((ControllerConfig(), False), (WALK, True)):
        traj = simulate("walker", duration=3.0, controller=config)
        k = _exchanges(traj)[1]  # the second exchange: the integral has run a whole step
        error = g.theta_sp3 - traj.torso_pitch
        hip = traj.torque[k, 0] if traj.support[k] == 0 else traj.torque[k, 2]
        integral = error[: k + 1].sum() * dt if carried else error[k] * dt
        expected = g.kp3 * error[k] + g.ki3 * integral
        assert abs(expected) < RobotSpec().hip_torque_limit  # not clipped
        assert hip == pytest.approx(expected, rel=1e-9, abs=1e-9)


def test_a_negative_ki3_runs_away_over_the_walk_and_a_positive_one_holds_the_setpoint():
    """robust-v1's ki3 = -40.5 is no integral while it restarts every step: kept over the walk, the
    torso pitches past 1 rad and the robot falls within 2 s; reset each step it walks 10 s."""
    gain_set = load_gain_set("robust-v1")
    table = dict(gain_set.settings["controller"])
    step = simulate(gain_set.gains, duration=10.0, controller=ControllerConfig(**table))
    walk = simulate(gain_set.gains, duration=10.0, controller=ControllerConfig(**table, torso_integral="walk"))
    assert not step.summary["fell"] and gain_set.gains.ki3 < 0
    assert walk.summary["fell"] and walk.summary["balance_time_s"] < 2.0
    assert np.abs(walk.torso_pitch).max() > 1.0


def test_the_controller_object_and_the_kernel_agree_with_the_walk_integral():
    traj = simulate("walker", duration=2.0, controller=WALK)
    spec = RobotSpec()
    assert_the_controller_replays(traj, load_gains("walker"), WALK, spec)


def test_a_bad_mode_is_a_one_line_error():
    with pytest.raises(BipedError, match="controller.torso_integral must be 'step' or 'walk', got 'torso'") as info:
        ControllerConfig.from_mapping({"torso_integral": "torso"})
    assert "\n" not in str(info.value)


def test_the_walk_summary_reports_the_torso_mean_lean_as_the_upright_term_measures_it():
    """summary["mean_abs_torso_pitch_rad"] is the mean |pitch| over every control tick, F_u's measure:
    robust-v1 leans 0.70 rad over 20 s, upright (the walk integral) 0.23 rad."""
    from biped.criteria import FitnessConfig, fitness

    lean = {}
    for name in ("robust-v1", "upright"):
        traj = simulate(name, duration=20.0)
        value = traj.summary["mean_abs_torso_pitch_rad"]
        assert value == float(np.abs(traj.torso_pitch).mean())
        config = FitnessConfig(upright_weight=1.0)
        assert fitness(traj, config=config).F_u == pytest.approx(1.0 - value / config.upright_scale, rel=1e-9)
        lean[name] = value
    assert lean["robust-v1"] > 0.65 and lean["upright"] < 0.25
