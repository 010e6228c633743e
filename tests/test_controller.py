import pytest

from biped.control.config import ControllerConfig
from biped.control.controller import Controller
from biped.control.fsm import FsmState, LegMode, Phase
from biped.control.gains import load_gains
from biped.robot.physics import Measurement
from biped.robot.spec import RobotSpec

from _controller import leg

GAINS = load_gains("p0")
CFG = ControllerConfig()
DT = CFG.control_period


def measurement(right=None, left=None, com_z=0.65, torso_pitch=0.0, time=0.0):
    return Measurement(time, torso_pitch, 0.0, 0.0, com_z, right or leg(), left or leg())


def standing_on(side, **support_kw):
    support = leg(heel_force=60.0, toe_force=60.0, **support_kw)
    return {side: support}


def make(state=None):
    c = Controller(GAINS)
    c.reset(state or FsmState(support="right", phase=Phase.BALANCE))
    return c


def test_balance_phase_torques_match_the_laws():
    c = make()
    g = GAINS
    right = leg(heel_force=60, toe_force=60, leg=0.05, leg_rate=0.3)
    left = leg(thigh=0.1, thigh_rate=1.0, foot=0.2, knee=0.4)
    hip_r, ankle_r, hip_l, ankle_l = c.step(measurement(right, left, torso_pitch=0.1))
    assert c.state.phase == Phase.BALANCE
    # support ankle, eq. (1), within its tipping bounds
    assert ankle_r == pytest.approx(g.ka1 * 0.05 + g.kw1 * 0.3)
    # support hip, eq. (5)
    e3 = g.theta_sp3 - 0.1
    assert hip_r == pytest.approx(g.kp3 * e3 + g.ki3 * e3 * DT)
    # swing hip, eq. (4), first branch
    e2 = g.theta_sp2 - 0.1
    assert hip_l == pytest.approx(g.kp2 * e2 + g.ki2 * e2 * DT + g.kw2 * (g.omega_sp2 - 1.0))
    # swing ankle, eq. (2)
    assert ankle_l == pytest.approx(g.kp1 * -0.2 + g.ki1 * -0.2 * DT)


def test_constant_support_ankle_bounds():
    cfg = ControllerConfig(support_ankle_bound="constant")
    for lean, expected in ((0.5, cfg.support_ankle_plantar_limit), (-0.5, -cfg.support_ankle_dorsi_limit)):
        c = Controller(GAINS, config=cfg)
        _, ankle, _, _ = c.step(measurement(leg(heel_force=60, toe_force=60, leg=lean, leg_rate=4 * lean)))
        assert ankle == expected
        assert c.saturated


def test_load_bounds_keep_the_centre_of_pressure_on_the_sole():
    spec = RobotSpec()
    c = make()
    # 80 N on the foot, ankle dorsiflexed 0.1 rad: the spring pushes the toe down by k * 0.1
    support = leg(heel_force=40, toe_force=40, ankle=-0.1, ankle_rate=0.0, leg=0.5, leg_rate=2.0)
    _, ankle, _, _ = c.step(measurement(support))
    passive = spec.ankle_stiffness * 0.1
    assert ankle == pytest.approx(CFG.cop_margin * 80 * spec.toe_lever - passive)
    assert c.saturated
    c = make()
    _, ankle, _, _ = c.step(measurement(leg(heel_force=40, toe_force=40, ankle=-0.1, leg=-0.5, leg_rate=-2.0)))
    assert ankle == pytest.approx(-(CFG.cop_margin * 80 * spec.heel_lever + passive))
    # a foot carrying almost nothing gets almost no torque, never above the constant limits
    c = make()
    _, ankle, _, _ = c.step(measurement(leg(heel_force=1.5, toe_force=1.5, leg=0.5, leg_rate=2.0)))
    assert 0.0 <= ankle <= CFG.cop_margin * 3.0 * spec.toe_lever + 1e-12
    c = make()
    _, ankle, _, _ = c.step(measurement(leg(heel_force=1e4, toe_force=1e4, leg=0.5, leg_rate=2.0)))
    assert ankle == CFG.support_ankle_plantar_limit


def test_support_exchange_then_push_off_then_ready():
    c = make()
    weight = RobotSpec().total_mass * RobotSpec().gravity
    right = leg(heel_force=0.0, toe_force=20.0, leg=0.3)
    left = leg(heel_force=weight, toe_force=0.0, leg=-0.2)  # heel strike, new leg behind vertical
    for _ in range(40):
        torques = c.step(measurement(right, left))
        if c.state.support == "left":
            break
    assert c.state == FsmState(support="left", phase=Phase.LOADING, steps=1)
    hip_r, ankle_r, hip_l, ankle_l = torques
    assert ankle_r == pytest.approx(GAINS.kpo * 0.2)  # push-off, eq. (3)
    assert ankle_l == 0.0  # the landing ankle is passive
    # the new support foot lands flat and its leg reaches vertical: Support Ready
    left_flat = leg(heel_force=60, toe_force=60, leg=0.0)
    c.step(measurement(right, left_flat))
    assert c.state.phase == Phase.BALANCE
    assert c.state.leg_mode("right") == LegMode.SWING


def test_integrators_reset_when_a_joint_changes_role():
    c = make()
    left = leg(thigh=-0.3)  # swing hip far from its setpoint: its integral grows
    right = leg(heel_force=60, toe_force=60)
    for _ in range(10):
        c.step(measurement(right, left))
    assert c.integral[("hip", "left")] == pytest.approx(10 * (GAINS.theta_sp2 + 0.3) * DT)
    # the left foot takes the weight: Support Exchange, the left hip becomes the support hip
    left_down = leg(thigh=-0.3, heel_force=300, toe_force=300)
    while c.state.support == "right":
        c.step(measurement(leg(), left_down, torso_pitch=GAINS.theta_sp3))
    assert c.integral[("hip", "left")] == pytest.approx(0.0)  # a fresh integral, and zero torso error
    assert c.integral[("hip", "right")] == pytest.approx((GAINS.theta_sp2 - 0.0) * DT)  # fresh swing integral


def test_release_when_swing_leg_is_ready():
    c = make()
    right = leg(heel_force=60, toe_force=60, leg=0.05)
    left = leg(thigh=GAINS.theta_sp2 + 0.01, knee=0.0)  # at the gait angle, knee stretched
    _, ankle_r, _, _ = c.step(measurement(right, left))
    assert c.state.phase == Phase.RELEASE
    assert ankle_r == 0.0


def test_falling_when_torso_drops():
    c = make()
    torques = c.step(measurement(leg(heel_force=60, toe_force=60), com_z=0.3))
    assert c.state.phase == Phase.FALLEN
    assert torques == (0.0, 0.0, 0.0, 0.0)


def test_falling_when_airborne_too_long():
    c = make()
    ticks = 0
    while c.state.phase != Phase.FALLEN and ticks < 100:
        c.step(measurement(leg(), leg()))  # no contact force at all
        ticks += 1
    # it fires on the first tick at which more than max_airborne_time has passed
    assert (ticks - 1) * DT <= CFG.max_airborne_time < ticks * DT + 1e-12
    c = make()
    for _ in range(ticks - 1):
        c.step(measurement(leg(), leg()))
    c.step(measurement(leg(heel_force=60), leg()))  # a foot touches again: the count restarts
    assert c.state.phase != Phase.FALLEN and c.airborne_time == 0.0
