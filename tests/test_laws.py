import pytest

from biped.control import laws


def test_support_ankle_eq1_is_state_feedback_on_the_leg():
    # leg leaning 0.1 rad forward and falling forward at 0.5 rad/s: push it back (plantarflexion)
    assert laws.support_ankle(0.1, 0.5, ka1=60.0, kw1=10.0) == pytest.approx(60 * 0.1 + 10 * 0.5)
    assert laws.support_ankle(-0.1, 0.0, ka1=60.0, kw1=10.0) == pytest.approx(-6.0)
    assert laws.support_ankle(0.0, 0.0, ka1=60.0, kw1=10.0) == 0.0


def test_swing_ankle_eq2_is_pi_on_foot_pitch():
    torque, integral = laws.swing_ankle(0.2, 0.01, kp1=20.0, ki1=2.0, dt=0.003)
    assert integral == pytest.approx(0.01 - 0.2 * 0.003)
    assert torque == pytest.approx(20 * -0.2 + 2 * integral)  # toe down -> lift the toe


def test_push_off_eq3_fades_to_zero_at_vertical():
    assert laws.push_off(-0.3, kpo=25.0) == pytest.approx(7.5)  # new support leg still behind: push
    assert laws.push_off(-0.1, kpo=25.0) == pytest.approx(2.5)
    assert laws.push_off(0.0, kpo=25.0) == 0.0
    assert laws.push_off(0.2, kpo=25.0) == 0.0  # never pulls


def test_swing_hip_eq4_both_branches():
    kw = dict(integral=0.0, kp2=20.0, ki2=2.0, kw2=3.0, theta_sp2=0.3, omega_sp2=4.0, dt=0.003)
    # below the gait angle: accelerate towards omega_sp2
    torque, integral = laws.swing_hip(0.1, 1.0, **kw)
    assert integral == pytest.approx(0.2 * 0.003)
    assert torque == pytest.approx(20 * 0.2 + 2 * integral + 3 * (4.0 - 1.0))
    # at or past it: brake towards zero speed
    torque, integral = laws.swing_hip(0.35, 1.0, **kw)
    assert torque == pytest.approx(20 * -0.05 + 2 * integral + 3 * (0.0 - 1.0))
    torque, _ = laws.swing_hip(0.3, 1.0, **kw)
    assert torque == pytest.approx(3 * (0.0 - 1.0))


def test_support_hip_eq5_is_pi_on_torso_pitch():
    torque, integral = laws.support_hip(0.15, 0.02, kp3=50.0, ki3=5.0, theta_sp3=0.05, dt=0.003)
    assert integral == pytest.approx(0.02 - 0.1 * 0.003)
    assert torque == pytest.approx(50 * -0.1 + 5 * integral)
