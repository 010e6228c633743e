"""Robustness grid: survival of walks under pushes, slopes, masses and friction; `biped robustness`."""

import json
import pickle

import pytest

from _cli import assert_one_line_error, run_main
from _images import assert_drawn, png_pixels
from biped.control.gains import load_gains
from biped.errors import BipedError
from biped.experiments import robustness as rb
from biped.sim.axes import AXES
from biped.sim.config import SimConfig
from biped.sim.simulate import simulate

pytestmark = pytest.mark.slow  # every test here runs the CLI or a learning run end to end

_NONE = {a.key: () for a in AXES.values() if a.refereed}  # every axis of the registry off


def grid(**axes):
    return rb.Grid(**{"push_phases": rb.PUSH_PHASES, **_NONE, **axes})


def test_no_push_survives_and_a_huge_push_does_not():
    result = rb.robustness("walker", duration=4.0, grid=grid(push_impulses=(0.0, 200.0), push_phases=(0.0,), push_step=2),
                           executor="serial")  # fmt: skip
    assert result.nominal["survived"]
    (zero, r0), (huge, r1) = result.cases
    assert (zero.kind, zero.value, huge.value) == ("push", 0.0, 200.0)
    assert r0 == result.nominal  # a 0 N s push is the nominal walk
    assert not r1["survived"] and r1["fell"]
    # the push is placed in step 2 of the nominal walk, at its exchange (phase 0)
    nominal = simulate("walker", duration=4.0, record="fitness")
    assert zero.time == huge.time == pytest.approx(nominal.exchange_states[2].time)
    # +200 N s fails, so the largest forward push survived is 0; the grid has no backward push to try
    assert result.pushes["0"] == {"forward": 0.0, "backward": None} == result.pushes["overall"]
    json.dumps(result.to_dict(), allow_nan=False)


def test_slope_mass_and_friction_cases_and_their_ranges(tmp_path):
    result = rb.robustness("walker", duration=4.0, grid=grid(slopes=(25.0,), start_speeds=(3.0,), mass_changes=(400.0,),
                           torso_mass_changes=(400.0,), frictions=(0.02,)), executor="serial")  # fmt: skip
    kinds = [(c.kind, c.value) for c, _ in result.cases]
    # every axis gets its nominal value
    assert kinds == [("slope", 0.0), ("slope", 25.0), ("mass", 0.0), ("mass", 400.0), ("torso_mass", 0.0),
                     ("torso_mass", 400.0), ("start_speed", 0.75), ("start_speed", 3.0), ("friction", 0.02),
                     ("friction", 0.8)]  # fmt: skip
    ok = {(c.kind, c.value): r["survived"] for c, r in result.cases}
    assert all(ok[(k, v)] for k, v in kinds if v in (0.0, 0.8))
    assert not ok[("slope", 25.0)] and not ok[("mass", 400.0)] and not ok[("friction", 0.02)]
    assert not ok[("start_speed", 3.0)]
    assert result.ranges["slope"] == [0.0, 0.0] and result.ranges["friction"] == [0.8, 0.8]
    assert result.ranges["start_speed"] == [0.75, 0.75]
    assert result.pushes == {} and result.grid["push"] == []
    paths = rb.write_robustness(result, tmp_path, title="t")
    assert [p.name for p in paths] == [rb.RESULT_NAME, rb.FIGURE_NAME]
    assert json.loads(paths[0].read_text()) == json.loads(json.dumps(result.to_dict()))  # the result, all of it
    assert_drawn(png_pixels(paths[1]))  # decoded whole, and drawn on
    assert "slope" in rb.format_report(result)


def test_a_mass_change_scales_links_and_the_torso_alone():
    runner = rb.CaseRunner(load_gains("walker"), SimConfig(), 1.0)
    base = SimConfig().robot
    heavy = runner.spec(rb.Case("mass", 50.0))
    assert heavy.shank_mass == pytest.approx(1.5 * base.shank_mass) and heavy.torso_inertia == pytest.approx(1.5 * base.torso_inertia)
    payload = runner.spec(rb.Case("torso_mass", -20.0))
    assert payload.torso_mass == pytest.approx(0.8 * base.torso_mass) and payload.thigh_mass == base.thigh_mass
    assert runner.spec(rb.Case("friction", 0.3)).friction == 0.3
    assert pickle.loads(pickle.dumps(runner)) == runner  # what the process and Ray evaluators need


def test_largest_push_and_contiguous_range_helpers():
    impulses = [-4, -2, -1, 1, 2, 4]
    ok = [True, False, True, True, True, False]
    assert rb._largest_push(impulses, ok, 1.0) == 2.0  # +4 fails
    assert rb._largest_push(impulses, ok, -1.0) == -1.0  # -2 fails, so -4 does not count
    assert rb._contiguous([-2, -1, 0, 1, 2], [True, False, True, True, False], 0) == [0.0, 1.0]
    assert rb._contiguous([-1, 0, 1], [True, False, True], 0) is None
    # a range that reaches either end of the grid includes that end
    assert rb._contiguous([-1, 0, 1, 2], [False, True, True, True], 0) == [0.0, 2.0]
    assert rb._contiguous([-2, -1, 0, 1], [True, True, True, False], 0) == [-2.0, 0.0]
    assert rb._contiguous([3, 1, 2], [True, True, True], 1) == [1.0, 3.0]  # in value order, not grid order
    assert rb._largest_push([1, 2, 4], [True, True, True], 1.0) == 4.0  # every push survived: the largest


def test_a_falling_gait_gets_no_pushes_but_a_report():
    result = rb.robustness("p0", duration=3.0, grid=grid(push_impulses=(5.0,), slopes=(1.0,)), executor="serial")
    assert not result.nominal["survived"] and result.pushes == {} and "no pushes" in result.note
    assert result.ranges["slope"] is None
    assert "does not survive" in rb.format_report(result)


def test_bad_grids_are_user_errors():
    with pytest.raises(BipedError, match="phases"):
        grid(push_phases=(1.0,))
    with pytest.raises(BipedError, match="slopes"):
        grid(slopes=(30.0,))
    with pytest.raises(BipedError, match=r"grid.start_speeds must be > 0, got 0"):
        grid(start_speeds=(0.0,))
    with pytest.raises(BipedError, match=r"grid.mass_changes is a change in percent, in \(-100, 1000\], got -100"):
        grid(mass_changes=(-100.0,))
    with pytest.raises(BipedError, match=r"grid.motor_strength_changes is a change in percent"):
        grid(motor_strength_changes=(5000.0,))
    with pytest.raises(BipedError, match="duration"):
        rb.robustness("walker", duration=-1.0, executor="serial")


@pytest.mark.parametrize("kwargs, fragment", [
    (dict(grid="x"), "robustness's grid must be a Grid (biped.Grid(slopes=..., ...)) or None, got str 'x'"),  # an AttributeError
    (dict(grid={}), "robustness's grid must be a Grid"),  # was: the whole default grid, {} being "not given"
    (dict(sim={}), "robustness's sim must be a SimConfig (SimConfig.for_gains(gains)"),
    (dict(sim="robust"), "got str 'robust'"),
    (dict(mfpt=0.01), "robustness's mfpt must be a MFPTConfig"),
])  # fmt: skip
def test_robustness_arguments_of_the_wrong_type_are_one_line(kwargs, fragment):
    with pytest.raises(BipedError) as err:
        rb.robustness("walker", executor="serial", **kwargs)
    assert fragment in str(err.value) and "\n" not in str(err.value)


def test_cli_robustness_json_and_files(tmp_path, capfd):
    proc = run_main(capfd, "robustness", "--gains", "walker", "--duration", "1", "--executor", "serial", "--json",
                   "--out", tmp_path / "r")  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert {"largest_push_Ns", "ranges", "nominal", "cases", "survived_definition"} <= set(out)
    assert "no pushes" in out["note"]  # a 1 s walk does not reach step 5
    assert (tmp_path / "r" / rb.RESULT_NAME).exists() and (tmp_path / "r" / rb.FIGURE_NAME).exists()


@pytest.mark.parametrize(
    "args, fragment",
    [
        (("--gains", "nope"), "no gains named 'nope'"),
        (("--duration", "0"), "--duration must be > 0"),
        (("--duration", "-2"), "--duration must be > 0"),
        (("--workers", "0"), "must be >= 1"),
    ],
)
def test_cli_robustness_bad_input_is_one_line(args, fragment, capfd):
    assert_one_line_error(run_main(capfd, "robustness", *args), fragment)


def test_cli_grid_options_and_the_configs_episode_and_perturbations(tmp_path, capfd):
    proc = run_main(capfd, "robustness", "--gains", "learned", "--duration", "8", "--push-impulses=-2,2", "--push-phases", "0,0.5",
                   "--push-step", "3", "--slopes", "none", "--start-speeds", "0.6,0.9", "--mass-changes", "none", "--torso-mass-changes", "none", "--motor-strength-changes", "none",
                   "--frictions", "none", "--floor-steps", "none", "--rough-heights", "none", "--executor", "serial",
                   "--json")  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert out["grid"]["push"] == [-2.0, 2.0] and out["grid"]["phase"] == [0.0, 0.5] and out["grid"]["push_step"] == 3
    assert set(out["largest_push_Ns"]) == {"0", "0.5", "overall"}
    assert set(out["ranges"]) == {"start_speed"} and out["grid"]["start_speed"] == [0.6, 0.75, 0.9]
    cfg = tmp_path / "c.toml"
    cfg.write_text("[episode]\nduration = 6.0\n[perturbations]\npush_phases = [0.25]\npush_impulses = [1.0]\npush_step = 2\n"
                   "start_speeds = []\nslopes = [1.0]\nmass_changes = [10.0]\nfrictions = []\n")  # fmt: skip
    proc = run_main(capfd, "robustness", "--gains", "learned", "--config", cfg, "--executor", "serial", "--json",
                   "--start-speeds", "none", "--floor-steps", "none", "--rough-heights", "none")  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert out["duration_s"] == 6.0 and out["grid"]["phase"] == [0.25] and out["grid"]["push"] == [1.0]
    assert out["grid"]["slope"] == [0.0, 1.0] and out["grid"]["mass"] == pytest.approx([0.0, 10.0])
    assert_one_line_error(run_main(capfd, "robustness", "--push-impulses", "1,x"), "needs comma-separated numbers")
    assert_one_line_error(run_main(capfd, "robustness", "--push-phases", "0.5,1.5"), "push_phases are fractions of a step in [0, 1)")


def test_a_grid_of_forward_pushes_only_reports_no_backward_push_tried():
    result = rb.robustness("walker", duration=4.0, grid=grid(push_impulses=(1.0,), push_phases=(0.0,), push_step=2),
                           executor="serial")  # fmt: skip
    assert result.pushes["0"]["backward"] is None and result.pushes["overall"]["backward"] is None
    assert result.pushes["overall"]["forward"] == 1.0
    assert "backward none tried" in rb.format_report(result)
    assert json.loads(json.dumps(result.to_dict()))["largest_push_Ns"]["overall"]["backward"] is None


def test_a_grid_of_more_than_20000_cases_is_refused_and_an_empty_one_stays_empty():
    """1000 push impulses at 1000 phases was a million walks, started without a word."""
    impulses, phases = tuple(0.01 * i for i in range(1, 1001)), tuple(i / 1000 for i in range(1000))
    with pytest.raises(BipedError, match=r"the robustness grid has 1,0\d\d,\d\d\d cases .* more than 20,000 \(about 50 times the referee's 413\)"):
        rb.Grid(push_impulses=impulses, push_phases=phases)
    assert rb.Grid().size == 413
    empty = rb.Grid(**{a.key: () for a in rb._GRID_AXES})
    assert empty.size == 0 and empty  # truthy: robustness(grid=empty) walks the nominal only, not Grid()


def test_the_push_at_every_phase_is_the_smallest_forward_and_the_backward_nearest_zero():
    """The referee's headline (target 3's '+2 / -3.5 N s at every phase'): a push of that size survives
    wherever in the step it comes, so it is the weakest phase's, not the strongest's."""
    phases = [{"forward": 2.0, "backward": -3.5}, {"forward": 3.0, "backward": -5.0}, {"forward": 2.5, "backward": -4.0}]
    assert rb._at_every_phase(phases) == {"forward": 2.0, "backward": -3.5}
    assert rb._at_every_phase([{"forward": None, "backward": -1.0}] * 2) == {"forward": None, "backward": -1.0}


def test_pushes_are_placed_at_their_phase_of_the_step_and_a_walk_too_short_for_the_step_gets_a_note():
    nominal = simulate("walker", duration=4.0, record="fitness").exchange_states  # 6 exchanges, 0.342 ... 3.582 s
    result = rb.robustness("walker", duration=4.0, grid=grid(push_impulses=(0.0,), push_phases=(0.5,), push_step=2),
                           executor="serial")  # fmt: skip
    (case, _), = result.cases
    assert case.time == pytest.approx(nominal[2].time + 0.5 * (nominal[3].time - nominal[2].time))  # mid-step 2
    assert result.push_times == {"0.5": case.time} and result.note == ""
    # step 5 needs exchanges 5 and 6: this walk has exchanges 0-5, so no pushes, and a note says why (and of
    # nothing else: the slopes are walked, and the only floor step asked for is none, the nominal walk)
    short = rb.robustness("walker", duration=4.0, grid=grid(push_impulses=(1.0,), push_phases=(0.0,), slopes=(1.0,),
                                                             floor_steps=(0.0,), push_step=len(nominal) - 1),
                          executor="serial")  # fmt: skip
    assert sorted((c.kind, c.value) for c, _ in short.cases) == [("floor_step", 0.0), ("slope", 0.0), ("slope", 1.0)]
    assert short.push_times == {} and short.pushes == {}
    assert short.note == "no pushes: the unperturbed walk has 6 support exchanges, and pushes are placed in step 5 (it needs 7)"


def test_floor_steps_at_every_phase_and_rough_ground_on_every_seed_but_their_nominal_once():
    """A floor step is walked at every phase and survives if it survives at all of them; rough ground is walked
    on every seed; the nominal value of each (0) is the one unperturbed walk.  No pushes: no push times."""
    result = rb.robustness("walker", duration=4.0, grid=grid(floor_steps=(0.001,), rough_heights=(0.001,),
                           rough_seeds=(1, 2), push_phases=(0.0, 0.5), push_step=2), executor="serial")  # fmt: skip
    cases = sorted((c.kind, c.value, c.phase, c.seed) for c, _ in result.cases)
    assert cases == [("floor_step", 0.0, None, None), ("floor_step", 0.001, 0.0, None), ("floor_step", 0.001, 0.5, None),
                     ("rough", 0.0, None, None), ("rough", 0.001, None, 1), ("rough", 0.001, None, 2)]
    assert all(r["survived"] for _, r in result.cases)  # a millimetre is nothing to walker
    assert result.survived("floor_step") == ([0.0, 0.001], [True, True])
    assert result.survived("rough") == ([0.0, 0.001], [True, True])
    assert result.push_times == {} and result.grid["push"] == [] and result.note == ""


def test_the_report_lists_survivors_outside_the_range_around_the_nominal():
    cases = [(rb.Case("slope", v), {"survived": ok}) for v, ok in ((-6.0, True), (-3.0, False), (0.0, True), (3.0, True))]
    result = rb.RobustnessResult(nominal={"survived": True, "steps": 9, "distance_m": 5.0}, cases=cases, push_times={},
                                 pushes={}, ranges={"slope": [0.0, 3.0]}, grid={}, duration=4.0)  # fmt: skip
    assert "  slope               0 .. 3 degrees   (3 of 4 survive; outside it also -6)" in rb.format_report(result)
    result.ranges["slope"] = None  # the nominal walk fell: every survivor is outside
    assert "none (the nominal walk does not survive)   (3 of 4 survive; outside it also -6, 0, 3)" in rb.format_report(result)


def test_a_case_label_names_its_phase_or_its_seed_and_nothing_else():
    assert rb.Case("push", 2.0, phase=0.25, time=3.1).label == "push +2 N s at phase 0.25"
    assert rb.Case("rough", 0.01, seed=101).label == "rough 0.01 m seed 101"
    assert rb.Case("slope", 2.0).label == "slope +2 degrees"


def test_a_grid_and_a_case_cannot_be_changed_after_their_checks():
    import dataclasses

    grid, case = rb.Grid(), rb.Case("slope", 2.0)
    for obj, field, value in ((grid, "push_step", -1), (case, "value", 1e9)):
        with pytest.raises(dataclasses.FrozenInstanceError):
            setattr(obj, field, value)
    assert hash(case) == hash(rb.Case("slope", 2.0))


def test_a_range_below_the_nominal_grows_one_value_at_a_time():
    assert rb._contiguous([-2, -1, 0], [False, True, True], 0) == [-1.0, 0.0]  # -2 failed: not in the range


def test_the_result_file_gives_a_seed_or_an_edge_only_to_cases_that_have_one():
    cases = [(rb.Case("rough", 0.01, seed=101), {"survived": True}), (rb.Case("slope", 2.0), {"survived": False}),
             (rb.Case("floor_step", 0.02, phase=0.5, x=1.25), {"survived": True})]
    result = rb.RobustnessResult(nominal={"survived": True, "steps": 9, "distance_m": 5.0}, cases=cases, push_times={},
                                 pushes={}, ranges={}, grid={}, duration=4.0)  # fmt: skip
    rough, slope, step = result.to_dict()["cases"]
    assert rough["seed"] == 101 and "edge_x_m" not in rough
    assert "seed" not in slope and "edge_x_m" not in slope and slope["survived"] is False
    assert step["edge_x_m"] == 1.25 and "seed" not in step


def test_the_figure_gets_a_panel_for_each_range_axis_that_was_walked_only(tmp_path, monkeypatch):
    import biped.viz.cycle_plots as plots

    seen = {}

    def survival_map(impulses, phases, table, others, path, title=""):
        seen.update(others)
        return path

    monkeypatch.setattr(plots, "survival_map", survival_map)
    cases = [(rb.Case("slope", v), {"survived": ok}) for v, ok in ((-3.0, False), (0.0, True), (3.0, True))]
    cases.append((rb.Case("push", 2.0, phase=0.5, time=3.0), {"survived": True}))
    result = rb.RobustnessResult(nominal={"survived": True, "steps": 9, "distance_m": 5.0}, cases=cases, push_times={},
                                 pushes={}, ranges={"slope": [0.0, 3.0]}, duration=4.0,
                                 grid={"push": [2.0], "phase": [0.5]})  # fmt: skip
    rb.write_robustness(result, tmp_path)
    assert seen == {"slope": ([-3.0, 0.0, 3.0], [False, True, True], "degrees")}  # no push panel, no empty ones


def test_the_report_shows_the_hazard_fit_only_when_there_is_one_and_a_fall_to_fit():
    from types import SimpleNamespace

    def report(hazard, falls):
        meta = SimpleNamespace(hazard=hazard, estimate=SimpleNamespace(falls=falls), note="")
        result = rb.RobustnessResult(nominal={"survived": True, "steps": 9, "distance_m": 5.0}, cases=[], push_times={},
                                     pushes={}, ranges={}, grid={}, duration=4.0, metastability=meta)  # fmt: skip
        return rb.format_report(result).splitlines()

    assert "    hazard 0.05 per step" in report("hazard 0.05 per step", 3)
    assert "    hazard 0.05 per step" not in report("hazard 0.05 per step", 0)
    assert "    None" not in report(None, 3)


@pytest.mark.parametrize("kind", ["x", None, "slopes"])
def test_survived_of_a_kind_no_axis_has_is_one_line_naming_the_axes(kind):
    # was a KeyError (hostile api3, s14)
    result = rb.RobustnessResult(nominal={}, cases=[], push_times={}, pushes={}, ranges={}, grid={}, duration=1.0)
    with pytest.raises(BipedError, match="survived's kind must be a perturbation axis, one of timed_push, slope"):
        result.survived(kind)
