"""The opt-in balance feedback on the swing hip's gait angle (controller.balance_feedback)."""

import json
import math
import os
import subprocess
import sys

import numpy as np
import pytest

from biped import _jit
from biped.control import laws
from biped.control.config import ControllerConfig
from biped.control.controller import Controller
from biped.control.fsm import FsmState, Phase
from biped.control.gains import load_gains
from biped.errors import BipedError
from biped.robot.physics import Measurement
from biped.robot.spec import RobotSpec
from biped.sim.simulate import simulate

from _controller import assert_the_controller_replays, leg

ON = dict(balance_feedback="swing-hip", balance_cd=0.4, balance_cv=0.25)
LEG = RobotSpec().thigh_length + RobotSpec().shank_length


def test_the_law_moves_the_gait_angle_with_the_hips_distance_and_speed():
    assert laws.balance_feedback(0.5, 0.0, 0.0, LEG, 0.4, 0.25) == 0.5  # hip over the ankle, at rest
    lean, rate = 0.2, 1.5
    d, v = LEG * math.sin(lean), LEG * math.cos(lean) * rate
    assert laws.balance_feedback(0.5, lean, rate, LEG, 0.4, 0.25) == pytest.approx(0.5 + 0.4 * d + 0.25 * v)
    assert laws.balance_feedback(0.5, -lean, -rate, LEG, 0.4, 0.25) < 0.5  # behind and slow: a shorter step


def _balance_step(config, thigh):
    """One BALANCE tick, the right leg supporting (leaning 0.1 rad forward at 1 rad/s), the left
    thigh at ``thigh`` with its knee straight; returns (left hip torque, phase after the tick)."""
    c = Controller(load_gains("walker"), config=config)
    c.reset(FsmState(support="right", phase=Phase.BALANCE))
    right = leg(heel_force=60.0, toe_force=60.0, leg=0.1, leg_rate=1.0)
    left = leg(thigh=thigh, thigh_rate=0.5)
    _, _, hip_left, _ = c.step(Measurement(0.0, 0.0, 0.0, 0.0, 0.65, right, left))
    return hip_left, c.state.phase


def test_the_swing_hip_law_and_the_gait_angle_event_use_the_effective_angle():
    g = load_gains("walker")
    effective = laws.balance_feedback(g.theta_sp2, 0.1, 1.0, LEG, ON["balance_cd"], ON["balance_cv"])
    assert effective > g.theta_sp2 + 0.05
    between = 0.5 * (g.theta_sp2 + effective)  # past the learned angle, short of the effective one
    hip_off, phase_off = _balance_step(ControllerConfig(), between)
    hip_on, phase_on = _balance_step(ControllerConfig(**ON), between)
    assert phase_off == Phase.RELEASE  # the paper's event: the gait angle is reached
    assert phase_on == Phase.BALANCE  # not yet the effective one
    dt = ControllerConfig().control_period
    e = effective - between
    assert hip_on == pytest.approx(g.kp2 * e + g.ki2 * e * dt + g.kw2 * (g.omega_sp2 - 0.5))
    assert hip_off != hip_on


def test_off_ignores_the_feedback_gains_bit_for_bit():
    base = simulate("walker", duration=3.0)
    ignored = simulate("walker", duration=3.0, controller=ControllerConfig(balance_cd=0.7, balance_cv=-0.3))
    assert np.array_equal(base.qpos, ignored.qpos) and base.summary == ignored.summary
    on = simulate("walker", duration=3.0, controller=ControllerConfig(**ON))
    assert not np.array_equal(base.qpos, on.qpos)


_SCRIPT = """
import json, sys
import numpy as np
from biped.control.config import ControllerConfig
from biped.sim.simulate import simulate
t = simulate("walker", duration=3.0, push=(1.2, 2.0), controller=ControllerConfig(**json.loads(sys.argv[1])))
np.savez(sys.argv[2], qpos=t.qpos, torque=t.torque)
"""


@pytest.mark.slow
@pytest.mark.skipif(not _jit.HAVE_NUMBA, reason="numba is not installed: everything already runs as plain Python")
def test_compiled_and_plain_python_agree_bit_for_bit_with_the_feedback_on(tmp_path):
    path = tmp_path / "plain.npz"
    env = dict(os.environ, BIPED_NO_JIT="1")
    subprocess.run([sys.executable, "-c", _SCRIPT, json.dumps(ON), str(path)], check=True, env=env, timeout=300)
    plain = np.load(path)
    traj = simulate("walker", duration=3.0, push=(1.2, 2.0), controller=ControllerConfig(**ON))
    assert np.array_equal(traj.qpos, plain["qpos"]) and np.array_equal(traj.torque, plain["torque"])


def test_the_controller_object_and_the_kernel_agree_with_the_feedback_on():
    config = ControllerConfig(**ON)
    traj = simulate("walker", duration=2.0, controller=config)
    spec = RobotSpec()
    assert_the_controller_replays(traj, load_gains("walker"), config, spec)


@pytest.mark.parametrize(
    "kwargs, fragment",
    [
        (dict(balance_feedback="simbicon"), "balance_feedback must be 'off' or 'swing-hip'"),
        (dict(balance_cd=float("nan")), "controller.balance_cd"),
        (dict(balance_cv="fast"), "controller.balance_cv"),
    ],
)
def test_bad_settings_are_one_line_errors(kwargs, fragment):
    with pytest.raises(BipedError, match=fragment) as info:
        ControllerConfig(**kwargs)
    assert "\n" not in str(info.value)


def test_the_settings_come_from_a_controller_table():
    config = ControllerConfig.from_mapping({"balance_feedback": "swing-hip", "balance_cd": 0.4, "balance_cv": 0.25})
    assert config == ControllerConfig(**ON)
    assert config.to_dict()["balance_feedback"] == "swing-hip"
