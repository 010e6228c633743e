"""The opt-in mirror step (controller.mirror_step): the swing leg's gait angle capped by the support leg's lean
while the stance turns slowly (after a stall)."""

import dataclasses

import numpy as np
import pytest

from biped.control import laws
from biped.control.config import LEARNABLE, ControllerConfig
from biped.control.controller import Controller
from biped.control.fsm import FsmState, Phase
from biped.control.gains import load_gains
from biped.robot.physics import Measurement
from biped.sim.simulate import simulate

from _controller import (
    assert_left_out_while_off, assert_one_line_config_error, assert_the_controller_replays, gain_set_parts, leg,
)

ON = dict(mirror_step="stance-lean", mirror_step_gain=1.0, mirror_step_offset=0.25, mirror_step_ref=0.8)


def test_the_law_by_hand():
    # support leg 0.15 rad behind vertical at 0.2 rad/s (< 0.8): cap 1.0 x |-0.15| + 0.25 = 0.40 < 0.5
    assert laws.mirror_step(0.5, -0.15, 0.2, 1.0, 0.25, 0.8) == pytest.approx(0.40, abs=1e-12)
    assert laws.mirror_step(0.5, 0.15, 0.2, 1.0, 0.25, 0.8) == pytest.approx(0.40, abs=1e-12)  # ahead: the same
    assert laws.mirror_step(0.5, 0.1, 0.2, 2.0, 0.1, 0.8) == pytest.approx(0.30, abs=1e-12)  # gain 2: 0.2 + 0.1
    assert laws.mirror_step(0.3, -0.15, 0.2, 1.0, 0.25, 0.8) == 0.3  # a gait angle under the cap: unchanged
    assert laws.mirror_step(0.5, -0.15, 0.8, 1.0, 0.25, 0.8) == 0.5  # at the reference rate: no cap
    assert laws.mirror_step(0.5, -0.15, 1.5, 1.0, 0.25, 0.8) == 0.5  # above it (an unpushed stance): no cap


def tick(controller, *, thigh, knee=0.5, lean=-0.15, rate=0.2):
    """One tick with the left leg the support (foot flat, ``lean`` rad at ``rate`` rad/s) and the right swinging
    (``thigh`` rad at rest, ``knee`` rad); returns the right (swing) hip's torque."""
    left = leg(heel_force=60.0, toe_force=40.0, leg=lean, leg_rate=rate, knee=0.0)
    right = leg(thigh=thigh, knee=knee)  # in the air
    return controller.step(Measurement(0.0, 0.0, 0.0, 0.0, 0.65, right, left))[0]


def test_the_swing_hip_drives_to_the_capped_angle_tick_by_tick():
    """walker's gains (kp2 20, ki2 2, kw2 1.5, theta_sp2 0.5, omega_sp2 4), dt 0.003 s, the thigh at 0.1 rad at rest
    in LOADING: law (4) on the error 0.40 - 0.1 = 0.3 (the cap) instead of 0.5 - 0.1 = 0.4."""
    g = load_gains("walker")
    dt = ControllerConfig().control_period
    torques = {}
    for name, config in (("on", ControllerConfig(**ON)), ("off", ControllerConfig())):
        c = Controller(g, config=config)
        c.reset(FsmState(support="left", phase=Phase.LOADING))
        torques[name] = tick(c, thigh=0.1, lean=-0.3)  # -0.3 rad: the support foot not yet under the hip
        assert c.state.phase == Phase.LOADING
        torques[name + " fast"] = tick(c, thigh=0.1, lean=-0.3, rate=1.2)  # a second tick, fast: no cap
    # lean -0.3: cap 0.3 + 0.25 = 0.55 > 0.5, the gait angle stands
    assert torques["on"] == torques["off"] == pytest.approx(20.0 * 0.4 + 2.0 * 0.4 * dt + 1.5 * 4.0, rel=1e-12)
    c = Controller(g, config=ControllerConfig(**ON))
    c.reset(FsmState(support="left", phase=Phase.LOADING))
    assert tick(c, thigh=0.1) == pytest.approx(20.0 * 0.3 + 2.0 * 0.3 * dt + 1.5 * 4.0, rel=1e-12)
    # the same integral (0.3 dt), now fast: the error 0.4 of the full gait angle
    assert tick(c, thigh=0.1, rate=1.2) == pytest.approx(20.0 * 0.4 + 2.0 * (0.3 + 0.4) * dt + 1.5 * 4.0, rel=1e-12)
    assert torques["on fast"] == torques["off fast"]


def test_the_swing_leg_is_ready_at_the_capped_angle():
    """In BALANCE the swing leg is ready (RELEASE) once its thigh reaches the gait angle with its knee stretched:
    0.45 rad is short of walker's 0.5, past the cap 0.05 + 0.25 = 0.30 with the support leg 0.05 rad ahead."""
    g = load_gains("walker")
    phases = {}
    for name, config in (("on", ControllerConfig(**ON)), ("off", ControllerConfig())):
        c = Controller(g, config=config)
        c.reset(FsmState(support="left", phase=Phase.BALANCE))
        tick(c, thigh=0.45, knee=0.0, lean=0.05, rate=0.3)
        phases[name] = c.state.phase
    assert phases == {"on": Phase.RELEASE, "off": Phase.BALANCE}


def test_off_is_the_paper_law_bit_for_bit_and_an_uncapping_setting_changes_nothing():
    assert ControllerConfig().mirror_step == "off"
    gains, config, spec = gain_set_parts("robust-floor-start")
    base = simulate(gains, duration=3.0, controller=config, spec=spec)
    same_configs = (dataclasses.replace(config, mirror_step_gain=0.0, mirror_step_offset=-1.0),  # off: unused
                    dataclasses.replace(config, mirror_step="stance-lean", mirror_step_ref=-100.0))  # never slow  # fmt: skip
    for same_config in same_configs:
        same = simulate(gains, duration=3.0, controller=same_config, spec=spec)
        assert np.array_equal(base.qpos, same.qpos) and np.array_equal(base.torque, same.torque)
        assert base.summary == same.summary
    on = simulate(gains, duration=3.0, controller=dataclasses.replace(config, **ON), spec=spec)
    assert not np.array_equal(base.torque, on.torque)  # it caps the start's slow first steps


def test_the_controller_object_and_the_kernel_agree_with_the_mirror_step_on():
    # the start phase off: it is a modulator of the simulation, which a bare Controller does not run
    gains, config, spec = gain_set_parts("robust-floor-start", start_phase="off", **ON)
    traj = simulate(gains, duration=1.5, controller=config, spec=spec)
    plain = simulate(gains, duration=1.5, controller=dataclasses.replace(config, mirror_step="off"), spec=spec)
    assert not np.array_equal(traj.torque, plain.torque)  # it did act
    assert_the_controller_replays(traj, gains, config, spec)


def test_the_settings_are_left_out_of_the_config_table_while_off_and_the_cap_is_learnable():
    """A run journalled before the mirror step existed keeps its identity."""
    assert_left_out_while_off("mirror_step", ON)
    assert {"mirror_step_gain", "mirror_step_offset"} <= set(LEARNABLE) and "mirror_step_ref" not in LEARNABLE


@pytest.mark.parametrize(
    "table, message",
    [
        ({"mirror_step": "on"}, "controller.mirror_step must be one of 'off', 'stance-lean', got 'on'"),
        ({"mirror_step_gain": float("inf")}, "controller.mirror_step_gain must be finite"),
        ({"mirror_step_offset": float("nan")}, "controller.mirror_step_offset must be finite"),
        ({"mirror_step_ref": "slow"}, "controller.mirror_step_ref must be a number, got 'slow'"),
    ],
)  # fmt: skip
def test_bad_settings_are_one_line_errors(table, message):
    assert_one_line_config_error(table, message)
