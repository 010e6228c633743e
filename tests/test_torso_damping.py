"""The opt-in torso-rate damping of law (5) (controller.torso_damping): tau = kp3 e + ki3 I - kd3 x pitch rate."""

import mujoco
import numpy as np
import pytest

from biped.control import laws
from biped.control.config import LEARNABLE, ControllerConfig
from biped.control.controller import measurement_vector
from biped.control.gains import load_gains
from biped.control.layout import MEASUREMENT
from biped.errors import BipedError
from biped.robot.mjcf import build_model
from biped.robot.physics import Physics
from biped.robot.spec import RobotSpec
from biped.sim.simulate import simulate

from _controller import assert_the_controller_replays

DAMPED = ControllerConfig(torso_damping=2.0)


def test_zero_is_the_default_and_bit_identical_to_the_paper_law():
    assert ControllerConfig().torso_damping == 0.0
    base = simulate("walker", duration=3.0)
    same = simulate("walker", duration=3.0, controller=ControllerConfig(torso_damping=0.0))
    assert np.array_equal(base.qpos, same.qpos) and np.array_equal(base.torque, same.torque)
    assert base.summary == same.summary


def test_the_damped_law_is_the_paper_law_minus_kd3_times_the_rate():
    torque, integral = laws.support_hip(0.3, 0.01, 18.0, 5.0, 0.2, 0.003)
    damped, same = laws.support_hip_damped(0.3, -1.5, 0.01, 18.0, 5.0, 2.0, 0.2, 0.003)
    # e = 0.2 - 0.3 = -0.1, I = 0.01 - 0.1 x 0.003 = 0.0097: 18 x -0.1 + 5 x 0.0097 - 2 x -1.5
    assert integral == same == pytest.approx(0.0097)
    assert torque == pytest.approx(-1.8 + 0.0485)
    assert damped == pytest.approx(-1.8 + 0.0485 + 3.0)


def test_the_support_hip_torque_in_a_walk_is_the_hand_computed_pid():
    """Every support-hip torque of a damped walk, rebuilt from the record's pitch and pitch rate (qvel[2])."""
    g = load_gains("walker")
    dt = ControllerConfig().control_period
    traj = simulate("walker", duration=2.0, controller=DAMPED)
    exchanges = np.flatnonzero(np.diff(traj.support) != 0) + 1
    start, stop = exchanges[1], exchanges[2]  # one whole step, the integral restarting at its first tick
    error = g.theta_sp3 - traj.torso_pitch
    rate = traj.qvel[:, 2]
    checked = 0
    for k in range(start, stop):
        hip = traj.torque[k, 0] if traj.support[k] == 0 else traj.torque[k, 2]
        expected = g.kp3 * error[k] + g.ki3 * error[start : k + 1].sum() * dt - 2.0 * rate[k]
        if abs(expected) < RobotSpec().hip_torque_limit:  # not clipped
            assert hip == pytest.approx(expected, rel=1e-9, abs=1e-9), k
            checked += 1
    assert checked > 0.9 * (stop - start)
    # and the term is not nothing: the undamped torque differs by 2 x the rate
    assert np.abs(rate[start:stop]).max() > 0.1


def test_the_controller_object_and_the_kernel_agree_with_the_damping():
    traj = simulate("walker", duration=2.0, controller=DAMPED)
    spec = RobotSpec()
    assert_the_controller_replays(traj, load_gains("walker"), DAMPED, spec)


def test_the_measurement_carries_the_torso_rate_last():
    spec = RobotSpec()
    model = build_model(spec)
    data = mujoco.MjData(model)
    data.qvel[2] = 0.7
    vector = measurement_vector(Physics(model, data, spec).measure())
    assert MEASUREMENT.names[-1] == "torso_rate" and vector[MEASUREMENT.at.torso_rate] == 0.7


def test_it_is_learnable_and_a_bad_value_is_a_one_line_error():
    assert "torso_damping" in LEARNABLE
    for bad in ("stiff", float("nan"), True):
        with pytest.raises(BipedError, match="controller.torso_damping") as info:
            ControllerConfig.from_mapping({"torso_damping": bad})
        assert "\n" not in str(info.value)
