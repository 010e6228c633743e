"""The commanded speed: the schedule parser, the rate limit, the gain schedule and the speed modulator."""

import math

import numpy as np
import pytest

from biped.control.command import DEFAULT_RATE, MAX_SPEED, SpeedCommand, format_speed, parse_speed
from biped.control.config import ControllerConfig
from biped.control.gains import load_gains
from biped.control.layout import PARAMS
from biped.control.speed import SCHEDULED, GainSchedule, SpeedModulator, anchor_table, check_anchors, segment_speeds
from biped.errors import BipedError
from biped.sim.simulate import simulate


# --- the parser ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("text, segments", [
    ("0.6", ((0.0, 0.6),)),
    (0.6, ((0.0, 0.6),)),
    (1, ((0.0, 1.0),)),
    ("0.5,0.8@15", ((0.0, 0.5), (15.0, 0.8))),
    ("0.5@0, 0.8@15 ,0.4@30.5", ((0.0, 0.5), (15.0, 0.8), (30.5, 0.4))),
    (f"{MAX_SPEED}", ((0.0, MAX_SPEED),)),
])  # fmt: skip
def test_the_parser_reads_a_speed_or_a_schedule(text, segments):
    assert parse_speed(text) == segments
    assert parse_speed(format_speed(segments)) == segments


@pytest.mark.parametrize("text, words", [
    ("fast", "token 'fast': the speed 'fast' is not a number"),
    ("0.5,x@3", "token 'x@3': the speed 'x' is not a number"),
    ("0.5,0.8@soon", "token '0.8@soon': the time 'soon' is not a number"),
    ("0", "token '0': the speed must be above 0 and at most 1.5 m/s, got 0"),
    ("-0.3", "the speed must be above 0"),
    ("2.0", "at most 1.5 m/s, got 2"),
    ("nan", "the speed must be finite"),
    ("0.5,inf@3", "the speed must be finite"),
    ("0.5@2", "the first segment starts at 0 s, got 2 s; write it 0.5 or 0.5@0"),
    ("0.5,0.8", "token '0.8' has no time: write it V@T"),
    ("0.5,0.8@10,0.6@10", "the times must increase, 10 s is not after 10 s"),
    ("0.5,0.8@10,0.6@5", "5 s is not after 10 s"),
    ("0.5,,0.8@3", "has an empty segment"),
    ("", "has an empty segment"),
    (True, "must be a number or a schedule text"),
])  # fmt: skip
def test_bad_input_is_one_line_naming_the_token(text, words):
    with pytest.raises(BipedError) as err:
        parse_speed(text)
    message = str(err.value)
    assert words in message and "\n" not in message


def test_the_controller_config_checks_its_speed_fields():
    assert ControllerConfig().speed == "" and ControllerConfig(speed=0.7).speed == 0.7
    assert ControllerConfig(speed="0.5,0.8@15").speed == "0.5,0.8@15"
    with pytest.raises(BipedError, match=r"token '0.8@-1'.*not after 0 s"):
        ControllerConfig(speed="0.5,0.8@-1")
    with pytest.raises(BipedError, match="controller.speed_rate must be > 0"):
        ControllerConfig(speed_rate=0)
    with pytest.raises(BipedError, match="controller.speed_ki must be >= 0"):
        ControllerConfig(speed_ki=-1)
    with pytest.raises(BipedError, match=r"speed_anchors\[0\] is missing 'kp1'"):
        ControllerConfig(speed_anchors=[{"speed": 0.5}])
    with pytest.raises(BipedError, match="two anchors at 0.5 m/s"):
        ControllerConfig(speed_anchors=[[0.5] + [1.0] * 15] * 2)


# --- the rate limit ------------------------------------------------------------------------------------
def test_the_rate_limit_by_hand():
    c = SpeedCommand.parse("0.5,0.8@10,0.7@13", rate=0.1)
    assert c.target(9.99) == 0.5 and c.target(10.0) == 0.8 and c.target(13.5) == 0.7
    assert c.at(0.0) == 0.5 and c.at(10.0) == 0.5
    assert c.at(11.5) == pytest.approx(0.65)  # 0.5 + 0.1 m/s per s x 1.5 s
    assert c.at(13.0) == pytest.approx(0.8)  # reached at 13 s: 0.3 m/s at 0.1 m/s per s
    assert c.at(13.4) == pytest.approx(0.76)
    assert c.at(14.0) == pytest.approx(0.7) and c.at(100.0) == 0.7  # never past the target
    c = SpeedCommand.parse("0.5,0.9@10,0.6@12", rate=0.1)  # a change before the ramp ends
    assert c.at(12.0) == pytest.approx(0.7)
    assert c.at(12.5) == pytest.approx(0.65) and c.at(13.0) == pytest.approx(0.6)
    times = np.arange(0.0, 20.0, 0.003)
    command = np.array([c.at(t) for t in times])
    assert np.abs(np.diff(command)).max() <= 0.1 * 0.003 + 1e-12  # no jump anywhere
    assert SpeedCommand.parse("0.5").rate == DEFAULT_RATE


def test_a_live_change_appends_a_segment():
    c = SpeedCommand.parse("0.5", rate=0.1).changed(4.0, 0.55)
    assert c.segments == ((0.0, 0.5), (4.0, 0.55))
    assert c.changed(4.0, 0.6).segments == ((0.0, 0.5), (4.0, 0.6))  # the same tick: replaced
    assert c.at(4.25) == pytest.approx(0.525)
    with pytest.raises(BipedError, match="the commanded speed must be above 0"):
        c.changed(5.0, 0.0)


def test_a_change_at_or_before_the_first_segment_replaces_it_and_a_later_one_keeps_every_earlier_segment():
    c = SpeedCommand.parse("0.5,0.8@10", rate=0.05)
    assert c.changed(0.0, 0.7).segments == ((0.0, 0.7),)  # at the start: the first segment's speed, not a second one
    assert c.changed(15.0, 0.7).segments == ((0.0, 0.5), (10.0, 0.8), (15.0, 0.7))
    assert c.changed(5.0, 0.7).segments == ((0.0, 0.5), (5.0, 0.7))  # a segment after the change is dropped


def test_when_each_segment_settles_and_which_commands_are_constant_by_hand():
    c = SpeedCommand.parse("0.5,0.8@10,0.6@20", rate=0.05)
    assert c.settled_at(0) == 0.0
    assert c.settled_at(1) == pytest.approx(10.0 + 0.3 / 0.05)  # 16 s
    assert c.settled_at(2) == pytest.approx(20.0 + 0.2 / 0.05)  # from 0.8 m/s, reached at 16 s: 24 s
    late = SpeedCommand.parse("0.5,0.9@10,0.6@12", rate=0.1)  # the ramp to 0.9 is cut at 0.7 m/s
    assert late.settled_at(2) == pytest.approx(12.0 + 0.1 / 0.1)
    assert SpeedCommand.parse("0.5").is_constant and SpeedCommand.parse("0.5,0.5@10").is_constant
    assert not c.is_constant


@pytest.mark.parametrize("kwargs, fragment", [
    (dict(segments=()), "needs segments starting at 0 s"),
    (dict(segments=((1.0, 0.5),)), "needs segments starting at 0 s"),
    (dict(segments=((0.0, 0.5),), rate=0.0), "speed_rate must be a positive number"),
    (dict(segments=((0.0, 0.5),), rate=float("nan")), "speed_rate must be a positive number"),
    (dict(segments=((0.0, 0.5),), start=0.0), "speed_start must be a positive number"),
    (dict(segments=((0.0, 0.5),), start=float("inf")), "speed_start must be a positive number"),
])  # fmt: skip
def test_a_command_refuses_what_no_schedule_is(kwargs, fragment):
    with pytest.raises(BipedError, match=fragment):
        SpeedCommand(**kwargs)


def test_the_speed_check_and_the_schedules_length_at_their_ends():
    from biped.control.command import MAX_SEGMENTS, check_speed

    assert check_speed(MAX_SPEED) == MAX_SPEED and check_speed(1) == 1.0
    for bad in (True, "0.5", float("nan"), None):
        with pytest.raises(BipedError, match="must be a finite number of m/s"):
            check_speed(bad)
    longest = ",".join(["0.5"] + [f"0.6@{k}" for k in range(1, MAX_SEGMENTS)])
    assert len(parse_speed(longest)) == MAX_SEGMENTS
    with pytest.raises(BipedError, match=f"has {MAX_SEGMENTS + 1} segments, at most {MAX_SEGMENTS}"):
        parse_speed(longest + f",0.7@{MAX_SEGMENTS}")
    assert SpeedCommand(((0.0, 0.8),), start=0.4).at(4.0) == pytest.approx(0.4 + 0.05 * 4)  # from the start speed


# --- the gain schedule ---------------------------------------------------------------------------------
def _anchor(speed, value):
    return [speed] + [value + k for k in range(len(SCHEDULED))]


def test_interpolation_between_anchors_by_hand():
    schedule = GainSchedule([_anchor(0.8, 10.0), _anchor(0.4, 2.0)])  # any order: sorted by speed
    k = np.arange(len(SCHEDULED))
    assert np.array_equal(schedule.at(0.4), 2.0 + k) and np.array_equal(schedule.at(0.8), 10.0 + k)
    # at 0.5 m/s: a quarter of the way from 0.4 to 0.8, so 2 + 0.25 x (10 - 2) = 4 for the first parameter
    assert schedule.at(0.5) == pytest.approx(4.0 + k)
    assert np.array_equal(schedule.at(0.3), 2.0 + k) and np.array_equal(schedule.at(1.2), 10.0 + k)  # end anchors


def test_anchor_tables_and_lists_agree():
    g = load_gains("sturdy")
    table = anchor_table(0.64, g, 0.7, -0.4)
    assert check_anchors([table]) == ((0.64, *g.to_vector(), 0.7, -0.4),)
    with pytest.raises(BipedError, match="unknown key 'kq1'"):
        check_anchors([{**table, "kq1": 1.0}])


def _tracked(kp, ki, limit, exchanges):
    """A SpeedModulator commanded 0.6 m/s fed steps of 0.25 m every 0.5 s (0.5 m/s), by hand."""
    m = SpeedModulator(SpeedCommand.parse("0.6"), None, kp=kp, ki=ki, limit=limit, thigh=0.25, shank=0.25)
    moved = []
    for k in range(1, exchanges + 1):
        m.pending_length = 0.25
        moved.append(m._track(0.5 * k, 0.6))
    return m, moved


def test_the_speed_tracking_pi_law_by_hand():
    """Tracking starts after TRACK_AFTER_STEPS exchanges, from the last stride's speed (two steps: 0.5 m in 1 s)."""
    from biped.control.speed import TRACK_AFTER_STEPS

    m, moved = _tracked(10.0, 0.0, 5.0, TRACK_AFTER_STEPS + 1)  # P alone: 10 x (0.6 - 0.5)
    assert moved == [False] * TRACK_AFTER_STEPS + [True] and m.tracking == pytest.approx(1.0)
    assert m.steps[-1][1:] == (pytest.approx(0.5), 0.6)
    m, moved = _tracked(10.0, 20.0, 1.5, TRACK_AFTER_STEPS + 1)  # 1 + 20 x 0.1 = 3, past the limit 1.5
    assert m.tracking == 1.5
    assert m.integral == pytest.approx((1.5 - 10.0 * 0.1) / 20.0)  # anti-windup: the integral the limit allows
    m, moved = _tracked(0.0, 0.0, 5.0, TRACK_AFTER_STEPS + 2)  # no gains: no tracking
    assert not any(moved) and m.tracking == 0.0


def test_the_step_length_from_a_section_point_by_hand():
    from biped.control.speed import step_length

    section = np.zeros(22)
    section[1:7] = 0.1, 0.4, 0.2, 0.0, -0.1, 0.3  # pitch; support hip, knee, ankle; swing hip, knee
    ahead = lambda hip, knee: 0.3 * math.sin(hip - 0.1) + 0.2 * math.sin(hip - 0.1 - knee)  # noqa: E731
    assert step_length(section, 0.3, 0.2) == pytest.approx(ahead(0.4, 0.2) - ahead(-0.1, 0.3), rel=0, abs=1e-15)


def test_anchors_must_be_a_list():
    for bad in (5, "fast", None):
        with pytest.raises(BipedError, match="must be a list of tables"):
            check_anchors(bad)


# --- the modulator in a walk ---------------------------------------------------------------------------
def _measured(traj):
    return traj.summary["speed_segments"]


def test_a_constant_command_at_an_anchor_walks_that_anchor_bit_for_bit():
    """fast's gains through the schedule (anchors efficient and fast, no tracking) walk as fast does."""
    fast, efficient = load_gains("fast"), load_gains("efficient")
    settings = dict(fast.settings["controller"])
    anchors = [anchor_table(0.45, efficient, 0.29, -1.03), anchor_table(0.74, fast, settings["balance_cd"],
                                                                      settings["balance_cv"])]  # fmt: skip
    # The gains handed to simulate are efficient's: the schedule alone makes them fast's.
    config = ControllerConfig(**{**settings, "speed": 0.74, "speed_anchors": anchors, "speed_ki": 0.0,
                                 "speed_start": 0.74})  # no launch ramp: the command is 0.74 m/s from 0 s
    walked = simulate(efficient.replace(), duration=6.0, controller=config, spec=None)
    nominal = simulate(fast, duration=6.0)
    assert np.array_equal(walked.qpos, nominal.qpos) and np.array_equal(walked.torque, nominal.torque)
    assert walked.summary["distance_m"] == nominal.summary["distance_m"]


def test_no_speed_leaves_the_walk_and_its_summary_as_they_were():
    traj = simulate("sturdy", duration=3.0)
    assert "speed_segments" not in traj.summary


def test_speed_tracking_moves_the_push_off_gain_toward_the_command():
    """Around sturdy, a slower command lowers kpo at each exchange; PI by hand on the recorded strides."""
    g = load_gains("sturdy")
    from biped.robot.spec import RobotSpec

    spec = RobotSpec.from_mapping(g.settings["robot"])
    modulator = SpeedModulator(SpeedCommand.parse(0.5), None, kp=2.0, ki=3.0, limit=5.0,
                               thigh=spec.thigh_length, shank=spec.shank_length)  # fmt: skip
    kpo = []

    class Spy(SpeedModulator.__bases__[0]):
        def at_tick(self, tick, time, params):
            kpo.append(params[PARAMS.at.kpo])

    simulate(g, duration=8.0, modulators=[modulator, Spy()])
    assert modulator.steps and kpo[0] == g.kpo
    integral, expected = 0.0, g.kpo
    for n, (_, speed, command) in enumerate(modulator.steps):
        if n >= 1:  # strides are measured from the third exchange on; the tracking acts from the fourth
            error = command - speed
            integral += error
            raw = 2.0 * error + 3.0 * integral
            offset = max(-5.0, min(5.0, raw))
            if offset != raw:  # anti-windup: the integral held where the limit is
                integral = (offset - 2.0 * error) / 3.0
            expected = g.kpo + offset
    assert kpo[-1] == pytest.approx(expected) and kpo[-1] < g.kpo


def test_segment_speeds_by_hand():
    time = np.arange(0.0, 30.0, 0.5)
    x = np.where(time < 10.0, 0.5 * time, 5.0 + 0.8 * (time - 10.0))
    rows = segment_speeds(SpeedCommand.parse("0.5,0.8@10"), time, x, 30.0)
    assert rows[0]["measured_mps"] == pytest.approx(0.5) and rows[0]["to_s"] == 10.0
    assert rows[1]["measured_mps"] == pytest.approx(0.8) and rows[1]["error"] == pytest.approx(0.0)
    short = segment_speeds(SpeedCommand.parse("0.5,0.8@10"), time, x, 12.0)
    assert short[1]["measured_mps"] is None and math.isnan(float("nan"))


def test_a_fast_command_launches_from_the_start_speed():
    c = SpeedCommand.parse("0.9,0.5@20", rate=0.05, start=0.65)
    assert c.initial == 0.65 and c.at(0.0) == 0.65
    assert c.at(2.0) == pytest.approx(0.75) and c.at(5.0) == pytest.approx(0.9) and c.at(19.0) == 0.9
    assert SpeedCommand.parse("0.4", start=0.65).at(0.0) == 0.4  # slower than the start: at once
    with pytest.raises(BipedError, match="speed_start must be > 0"):
        ControllerConfig(speed_start=0.0)


# --- the command line ----------------------------------------------------------------------------------
def test_walk_reports_each_segment_against_its_command(capfd):
    from _cli import run_main

    proc = run_main(capfd, "walk", "--gains", "sturdy", "--speed", "0.55,0.7@8", "--duration", "16", "--json")
    assert proc.returncode == 0, proc.stderr
    import json

    summary = json.loads(proc.stdout)
    assert summary["speed_command"] == "0.55,0.7@8"
    first, second = summary["speed_segments"]
    assert (first["from_s"], first["to_s"], first["command_mps"]) == (0.0, 8.0, 0.55)
    assert second["command_mps"] == 0.7 and second["measured_mps"] > first["measured_mps"]


@pytest.mark.parametrize("speed, fragment", [
    ("0.5,x@3", "token 'x@3': the speed 'x' is not a number"),
    ("0.5,0.8@2,0.6@1", "the times must increase"),
    ("3", "at most 1.5 m/s"),
])  # fmt: skip
def test_bad_speed_on_the_command_line_is_one_line_and_exit_2(speed, fragment, capfd):
    from _cli import assert_one_line_error, run_main

    assert_one_line_error(run_main(capfd, "walk", "--speed", speed), fragment)


# --- training over commanded speeds --------------------------------------------------------------------
def test_the_gain_sets_own_gains_as_an_anchor():
    """speed_self: the gains handed over are the anchor at that speed; halfway to another, the mean."""
    fast, sturdy = load_gains("fast"), load_gains("sturdy")
    c = dict(fast.settings["controller"])
    anchor = anchor_table(0.6, sturdy, 0.7, -0.4)
    from biped.control.speed import speed_modulator
    from biped.robot.spec import RobotSpec

    config = ControllerConfig(**c, speed=0.7, speed_self=0.8, speed_anchors=[anchor], speed_ki=0.0, speed_start=1.0)
    from biped.control.controller import controller_params

    params = np.array(controller_params(fast, config, RobotSpec()))
    modulator = speed_modulator(config, RobotSpec())
    params0 = params.copy()
    modulator.reset(params0)
    modulator.at_tick(0, 0.0, params)
    want = 0.5 * (sturdy.to_vector() + fast.to_vector())  # 0.7 m/s: halfway between 0.6 and 0.8
    got = params[[getattr(PARAMS.at, n) for n in SCHEDULED[:13]]]
    assert got == pytest.approx(want, rel=1e-12)
    assert params[PARAMS.at.balance_cd] == pytest.approx(0.5 * (0.7 + c["balance_cd"]))
    with pytest.raises(BipedError, match="speed_self .0.6 m/s. is the speed of an anchor"):
        ControllerConfig(**c, speed_self=0.6, speed_anchors=[anchor])


def test_the_commanded_speed_axis_sets_each_episodes_command():
    from biped.sim.axes import AXES, Scenario
    from biped.robot.spec import RobotSpec
    from biped.sim.initial import InitialCondition

    a = AXES["commanded_speed"]
    base = Scenario("nominal", RobotSpec(), ControllerConfig(speed="0.6,0.8@10"), InitialCondition(), 20.0)
    assert a.key == "commanded_speeds" and a.nominal(base) == 0.6
    assert a.apply(base, 0.85).controller.speed == 0.85
    assert a.nominal(base.replace(controller=ControllerConfig())) == 0.0  # no command
    assert a.apply(base, 0.0).controller.speed == ""
    with pytest.raises(BipedError, match=r"perturbations.commanded_speeds must be above 0 and at most 1.5 m/s, got 2"):
        a.values([0.5, 2.0])


def test_f_v_scores_an_episode_against_its_own_command():
    """By hand: segments 2 % slow and 10 % fast score 1 - mean(0.02, 0.10) = 0.94, whatever target_speed is."""
    from biped.criteria import FitnessConfig, fitness

    traj = simulate("sturdy", duration=13.0, controller=ControllerConfig(
        **load_gains("sturdy").settings["controller"], speed="0.6,0.65@6"))  # fmt: skip
    segments = traj.summary["speed_segments"]
    assert segments[0]["measured_mps"] is None  # 6 s: under a second left after settling
    cfg = FitnessConfig(speed_weight=1.0, target_speed=3.0)
    first = fitness(traj, config=cfg).F_v
    v = segments[1]["measured_mps"]
    assert first == pytest.approx(0.5 * (cfg.criterion_floor + 1.0 - abs(v - 0.65) / 0.65))
    traj.summary["speed_segments"] = [dict(segments[1], measured_mps=0.6 * 0.98, command_mps=0.6),
                                      dict(segments[1], measured_mps=0.65 * 1.1, command_mps=0.65)]  # fmt: skip
    assert fitness(traj, config=cfg).F_v == pytest.approx(0.94)


# --- the shipped cruise --------------------------------------------------------------------------------
@pytest.mark.slow
@pytest.mark.parametrize("speed", [0.45, 0.85])
def test_cruise_holds_two_commanded_speeds(speed):
    """Issue 20's first target at two speeds: 30 s walks, the last 20 s within 5 % of the command."""
    from biped.control.gains import load_gain_set

    cruise = load_gain_set("cruise")
    config = ControllerConfig.from_mapping({**cruise.settings["controller"], "speed": speed})
    traj = simulate(cruise.gains, duration=30.0, controller=config)
    assert not traj.summary["fell"]
    (row,) = segment_speeds(SpeedCommand.parse(speed), traj.time, traj.torso_com[:, 0], 30.0, settle=10.0)
    assert abs(row["error"]) < 0.05, row  # measured 0.5 % and 0.2 %


def test_cruise_walks_its_own_default_command_and_the_cli_overrides_it():
    from biped.control.gains import load_gain_set

    settings = load_gain_set("cruise").settings["controller"]
    assert settings["speed"] == 0.9 and settings["speed_self"] == 0.9 and len(settings["speed_anchors"]) == 3


def test_analyze_takes_one_speed_and_robustness_a_list(capfd):
    from _cli import assert_one_line_error, run_cli, run_main

    assert_one_line_error(run_main(capfd, "analyze", "--speed", "0.5,0.8@10"), "takes one speed in m/s")
    # a gain set without a schedule: the command changed nothing and was taken without a word
    assert_one_line_error(run_main(capfd, "analyze", "--gains", "p0", "--speed", "0.6"),
                          "p0 has no schedule ([controller] speed_anchors), so its cycle is the same at every command")  # fmt: skip
    assert_one_line_error(run_main(capfd, "robustness", "--speeds", "0.5,fast"), "the speed 'fast' is not a number")
    assert_one_line_error(run_main(capfd, "robustness", "--speeds", "0.5", "--speed", "0.6", "--slopes", "none"),
                          "--speeds walks the grid at each of its speeds; drop --speed")  # fmt: skip
    # a process of its own: had the check gone, this process would serve the viewer for ever
    assert_one_line_error(run_cli("view", "--speed", "0"), "the speed must be above 0")


@pytest.mark.slow
def test_robustness_per_commanded_speed(tmp_path, capfd):
    """A small grid (one push each way at one phase, 8 s walks) at two commanded speeds: one report each."""
    import json

    from _cli import run_main
    from biped.sim.axes import AXES

    none = [arg for a in AXES.values() if a.refereed and a.key != "push_impulses" for arg in (a.flag, "none")]
    proc = run_main(capfd, "robustness", "--gains", "cruise", "--speeds", "0.5,0.8", "--duration", "8", *none,
                   "--push-impulses=-1,1", "--push-phases", "0.5", "--json", "--executor", "serial",
                   "--out", tmp_path / "referee")  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    reports = json.loads(proc.stdout)
    assert sorted(reports) == ["0.5", "0.8"]
    assert all(r["nominal"]["survived"] for r in reports.values())
    assert reports["0.8"]["nominal"]["distance_m"] > reports["0.5"]["nominal"]["distance_m"]
    for speed in reports:  # a folder per speed, the same report in it
        assert json.loads((tmp_path / "referee" / f"speed_{speed}" / "robustness.json").read_text()) == reports[speed]


def test_a_speed_modulator_without_self_speed_tracks_kpo_alone():
    """The gain set's own parameters are no anchor unless self_speed is given (> 0)."""
    m = SpeedModulator(SpeedCommand.parse("0.6"), None, kp=1.0, ki=1.0, limit=1.0, thigh=0.25, shank=0.25)
    assert m.self_speed == 0.0 and m.names == ("kpo",)
    with_self = SpeedModulator(SpeedCommand.parse("0.6"), None, kp=1.0, ki=1.0, limit=1.0, thigh=0.25, shank=0.25,
                               self_speed=0.7)  # fmt: skip
    assert with_self.names == SCHEDULED


def test_the_speed_modulator_leaves_a_small_kpo_as_it_is():
    """kpo (law (3)'s push-off gain) is held at 0 or more, not at any larger floor: a gain set's 0.5 stays 0.5."""
    m = SpeedModulator(SpeedCommand.parse("0.6"), None, kp=1.0, ki=1.0, limit=1.0, thigh=0.25, shank=0.25)
    params = np.zeros(PARAMS.size)
    params[PARAMS.at.kpo] = 0.5
    m.at_tick(0, 0.0, params)  # the first tick: the command changes from none, kpo written
    assert params[PARAMS.at.kpo] == 0.5


def test_a_p_law_past_its_limit_is_clipped_and_keeps_no_integral():
    """With ki = 0 there is no integral to hold at the limit (the anti-windup's division is never made)."""
    from biped.control.speed import TRACK_AFTER_STEPS

    m, moved = _tracked(100.0, 0.0, 2.0, TRACK_AFTER_STEPS + 2)  # 100 x 0.1 = 10, past the limit 2
    assert moved[-2:] == [True, True] and m.tracking == 2.0
    assert m.integral == pytest.approx(0.2)  # the errors summed (0.1 per step), unused by a P law


@pytest.mark.parametrize("value", [10**400, -(10**400)])
def test_a_speed_of_an_integer_beyond_the_float_range_is_one_line(value):
    # math.isfinite(10**400) raised Python's OverflowError (research/hostile api3, s14)
    from biped.control.command import check_speed
    from biped.errors import BipedError

    with pytest.raises(BipedError, match="speed must be a finite number"):
        check_speed(value)
    with pytest.raises(BipedError, match="speed must be a finite number"):
        ControllerConfig(speed=value)
