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


def test_a_snapshot_is_a_frozen_value_whose_array_holds_exactly_its_fields():
    """The tick's memory vector by hand (layout STATE): support 0 right / 1 left, the phase's and the step
    count's numbers, the forces, the three integrals, the airborne and release clocks, and a fresh 0 for the
    saturation flag (a restored controller has clipped nothing yet)."""
    import dataclasses

    from biped.control.controller import ControllerSnapshot
    from biped.control.layout import STATE

    snap = ControllerSnapshot(FsmState(support="left", phase=Phase.RELEASE, steps=3), (1.5, 2.5), (0.1, 0.2, 0.3), 0.04)
    with pytest.raises(dataclasses.FrozenInstanceError):
        snap.airborne_time = 0.0
    assert snap.release_time == 0.0
    expected = {"support": 1.0, "phase": 2.0, "steps": 3.0, "force_right": 1.5, "force_left": 2.5, "i_support_hip": 0.1,
                "i_swing_hip": 0.2, "i_swing_ankle": 0.3, "airborne": 0.04, "saturated": 0.0, "release_time": 0.0}
    assert dict(zip(STATE.names, snap.to_array())) == expected
    assert ControllerSnapshot.from_array(snap.to_array()) == snap
    c = make()
    c.restore(snap)
    assert c.saturated is False and c.state == snap.state


def test_reset_puts_the_robots_weight_on_the_support_foot_and_none_on_the_other():
    weight = RobotSpec().total_mass * RobotSpec().gravity  # 13.3 kg x 9.81 m/s^2
    assert make(FsmState(support="right")).filtered_force == {"right": pytest.approx(weight, rel=1e-15), "left": 0.0}
    assert make(FsmState(support="left")).filtered_force == {"right": 0.0, "left": pytest.approx(weight, rel=1e-15)}


def test_the_integral_view_reports_the_swing_ankles_only_in_balance_and_release():
    from biped.control.controller import ControllerSnapshot

    c = make()
    for phase, ankle in ((Phase.LOADING, 0.0), (Phase.BALANCE, 0.3), (Phase.RELEASE, 0.3)):
        c.restore(ControllerSnapshot(FsmState(support="right", phase=phase), (0.0, 0.0), (0.1, 0.2, 0.3), 0.0))
        assert c.integral == {("hip", "right"): 0.1, ("hip", "left"): 0.2, ("ankle", "right"): 0.0, ("ankle", "left"): ankle}


def test_the_measurement_vector_by_hand():
    """Layout MEASUREMENT: torso pitch, COM height, each leg's LEG fields (right, then left), the torso's rate."""
    from biped.control.controller import measurement_vector
    from biped.control.layout import LEG, LEG_FIELDS, MEASUREMENT

    right = leg(**{f: 1.0 + i for i, f in enumerate(LEG_FIELDS)})
    left = leg(**{f: 20.0 + i for i, f in enumerate(LEG_FIELDS)})
    v = measurement_vector(Measurement(0.0, 0.1, 0.7, 0.0, 0.65, right, left))
    assert len(v) == MEASUREMENT.size == 3 + 2 * LEG.size
    at = MEASUREMENT.at
    assert (v[at.torso_pitch], v[at.com_z], v[at.torso_rate]) == (0.1, 0.65, 0.7)
    assert v[at.right:at.right + LEG.size] == [1.0 + i for i in range(LEG.size)]
    assert v[at.left:at.left + LEG.size] == [20.0 + i for i in range(LEG.size)]


def test_the_params_vector_carries_each_option_as_a_flag_and_the_leg_by_hand():
    """controller_params by hand: each switch is 0 when off and 1 when on (the load bound is on by default, the
    other four opt-in laws off); the leg length the balance feedback uses is thigh + shank (0.5 m: hip to
    ankle), g / L over the same."""
    from biped.control.controller import controller_params
    from biped.control.layout import PARAMS

    at = PARAMS.at
    spec = RobotSpec()
    assert controller_params(GAINS, CFG, spec)[at.load_bound] == 1.0
    off = controller_params(GAINS, ControllerConfig(support_ankle_bound="constant"), spec)
    on = controller_params(GAINS, ControllerConfig(support_ankle_bound="load", retraction="release", torso_integral="walk",
                                                   push_off_end="toe-off", balance_feedback="swing-hip"), spec)  # fmt: skip
    for name in ("load_bound", "retraction", "torso_carry", "push_off_toe_off", "balance"):
        assert (off[getattr(at, name)], on[getattr(at, name)]) == (0.0, 1.0), name
    assert off[at.leg_length] == pytest.approx(0.5, abs=1e-15)
    assert off[at.g_over_l] == pytest.approx(9.81 / 0.5, rel=1e-15)
    assert off[at.fall_height] == pytest.approx(CFG.fall_height_fraction * 0.66, rel=1e-12)


@pytest.mark.parametrize("kwargs, fragment", [
    (dict(gains="p0"), "the Controller's gains must be a biped.Gains (biped.load_gains(name) gives them), got str 'p0'"),
    (dict(gains=None), "the Controller's gains must be a biped.Gains (biped.load_gains(name) gives them), got NoneType None"),
    (dict(gains=GAINS.to_dict()), "the Controller's gains must be a biped.Gains (biped.load_gains(name) gives them), got dict "),
    (dict(gains=GAINS, config={}), "the Controller's config must be a biped.ControllerConfig (or None for the defaults), got dict {}"),
    (dict(gains=GAINS, config="x"), "the Controller's config must be a biped.ControllerConfig (or None for the defaults), got str 'x'"),
    (dict(gains=GAINS, spec="x"), "the Controller's spec must be a biped.RobotSpec (or None for the default robot), got str 'x'"),
])  # fmt: skip
def test_a_controller_of_the_wrong_types_is_one_line(kwargs, fragment):
    """Each was an AttributeError from controller_params, and config={} silently the default config
    (research/hostile/probe.py, s13)."""
    from biped.errors import BipedError

    gains = kwargs.pop("gains")
    with pytest.raises(BipedError) as err:
        Controller(gains, **kwargs)
    assert str(err.value).startswith(fragment)
    assert Controller(GAINS, config=None, spec=None).config == CFG  # None: the defaults


@pytest.mark.parametrize("method, value, message", [
    ("reset", "x", "Controller.reset takes a biped FsmState"), ("reset", {}, "Controller.reset takes a biped FsmState"),
    ("restore", None, "Controller.restore takes what Controller.snapshot"),
    ("step", None, "Controller.step takes a biped Measurement"), ("step", "x", "Controller.step takes a biped Measurement"),
])
def test_the_controllers_methods_refuse_arguments_of_the_wrong_kind(method, value, message):
    # AttributeErrors ('str' object has no attribute 'support'), and {} was taken as the default state (hostile api3)
    from biped.errors import BipedError

    controller = Controller(load_gains("p0"))
    with pytest.raises(BipedError, match=message):
        getattr(controller, method)(value)
