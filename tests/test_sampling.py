"""The random-scenario referee (biped.experiments.sampling, ``biped robustness --sample``): its draws,
its interval, combined scenarios, determinism across executors, its input messages."""

from __future__ import annotations

import math

import numpy as np
import pytest

from biped.analysis.metastability import clopper_pearson
from biped.errors import BipedError
from biped.experiments.sampling import ROUGH_SEED_LOW, SampleRunner, SamplingConfig, draw, format_sampled, sampled
from biped.sim.axes import combined, step_at
from biped.sim.config import SimConfig
from biped.sim.simulate import simulate

from tests._cli import assert_one_line_error, run_main

OFF = dict(push_impulses="none", slopes="none", start_speeds="none", mass_changes="none", torso_mass_changes="none",
           frictions="none", motor_strength_changes="none", rough_heights="none", floor_steps="none")  # fmt: skip


# --- the interval ---------------------------------------------------------------------------


def _binomial_cdf(k: int, n: int, p: float) -> float:
    return sum(math.comb(n, i) * p**i * (1 - p) ** (n - i) for i in range(k + 1))


@pytest.mark.parametrize("k, n", [(3, 10), (17, 20), (180, 200)])
def test_clopper_pearson_ends_are_where_each_binomial_tail_is_two_and_a_half_percent(k, n):
    low, high = clopper_pearson(k, n)
    assert 1 - _binomial_cdf(k - 1, n, low) == pytest.approx(0.025, abs=1e-9)  # P(X >= k | low)
    assert _binomial_cdf(k, n, high) == pytest.approx(0.025, abs=1e-9)  # P(X <= k | high)
    assert low < k / n < high


def test_clopper_pearson_at_none_and_all_is_still_two_sided():
    assert clopper_pearson(0, 10) == (0.0, pytest.approx(1 - 0.025 ** (1 / 10)))
    assert clopper_pearson(10, 10) == (pytest.approx(0.025 ** (1 / 10)), 1.0)
    assert clopper_pearson(3, 10) == (pytest.approx(0.06673, abs=1e-5), pytest.approx(0.65245, abs=1e-5))  # the tables' values
    with pytest.raises(BipedError, match="cannot exceed"):
        clopper_pearson(11, 10)


# --- the draws ------------------------------------------------------------------------------


def test_drawn_values_lie_in_their_ranges_and_both_push_signs_come():
    c = SamplingConfig(samples=60, seed=3)
    samples = draw(c)
    ranges = {"slope": c.slopes, "start_speed": c.start_speeds, "mass": c.mass_changes, "torso_mass": c.torso_mass_changes,
              "friction": c.frictions, "motor_strength": c.motor_strength_changes, "rough": c.rough_heights,
              "floor_step": c.floor_steps}  # fmt: skip
    for s in samples:
        for name, (low, high) in ranges.items():
            assert low <= s.values[name] <= high, (name, s)
        assert c.push_impulses[0] <= abs(s.values["push"]) <= c.push_impulses[1]
        for k, phase in (s.push_at, s.floor_step_at):
            assert isinstance(k, int) and c.push_steps[0] <= k <= c.push_steps[1] and 0 <= phase < 1
        assert s.rough_seed >= ROUGH_SEED_LOW
    pushes = np.array([s.values["push"] for s in samples])
    assert (pushes > 0).any() and (pushes < 0).any()
    assert {s.push_at[0] for s in samples} == set(range(c.push_steps[0], c.push_steps[1] + 1))
    assert len({s.values["slope"] for s in samples}) == 60  # continuous values, none repeated
    assert draw(SamplingConfig(samples=5, seed=3)) == samples[:5]  # sample i does not depend on N


def test_a_switched_off_range_gives_the_nominal_value_and_moves_no_other_draw():
    sim = SimConfig.for_gains("robust-step")
    nominal = sim.nominal()
    off = draw(SamplingConfig(samples=3, **OFF))
    runner = SampleRunner("robust-step", sim, 2.0)
    for s in off:
        assert s.values == {} and s.push_at is None and s.floor_step_at is None and s.rough_seed is None
        base, placed = runner.scenario(s)
        assert placed == {}
        assert base.slope_deg == nominal.slope_deg and base.robot == nominal.robot and base.initial == nominal.initial
        assert base.terrain == nominal.terrain and base.push is None
    one = draw(SamplingConfig(samples=3, **{**OFF, "slopes": (-3.0, 3.0)}))
    every = draw(SamplingConfig(samples=3))
    assert [s.values["slope"] for s in one] == [s.values["slope"] for s in every]
    fixed = draw(SamplingConfig(samples=3, **{**OFF, "frictions": (0.6, 0.6)}))
    assert [s.values["friction"] for s in fixed] == [0.6] * 3
    assert runner.base(fixed[0]).robot.friction == 0.6


# --- combined scenarios ---------------------------------------------------------------------


def test_combined_applies_each_axis_and_they_add_up():
    nominal = SimConfig.for_gains("robust-step").nominal().replace(duration=3.0, push=None)
    s = combined(nominal, {"slope": 2.0, "mass": 10.0, "torso_mass": 10.0, "friction": 0.6, "timed_push": (1.5, 2.0),
                           "rough": (0.005, 7), "floor_step": (0.25, -0.01)})  # fmt: skip
    assert s.slope_deg == 2.0 and s.push == (1.5, 2.0) and s.robot.friction == 0.6
    assert s.robot.torso_mass == pytest.approx(nominal.robot.torso_mass * 1.21)
    assert s.robot.thigh_mass == pytest.approx(nominal.robot.thigh_mass * 1.1)
    assert s.terrain.rough_height == 0.005 and s.terrain.rough_seed == 7 and s.floor_step == (0.25, -0.01)
    stepped = s.edge_terrain(1.0, 0.4)
    assert stepped.rough_height == 0.005 and len(stepped.floor_steps) == 1  # the step keeps the rough ground
    assert "slope +2 degrees" in s.label and "push +2 N s at 1.5 s" in s.label
    with pytest.raises(BipedError, match="one push"):
        combined(nominal, {"timed_push": (1.0, 1.0), "push": (0.5, 1.0)})


def test_a_push_plus_a_slope_is_neither_alone():
    nominal = SimConfig.for_gains("robust-step").nominal().replace(duration=2.5, push=None)
    walks = {}
    for name, values in {"push": {"timed_push": (1.5, 2.0)}, "slope": {"slope": 2.0},
                         "both": {"timed_push": (1.5, 2.0), "slope": 2.0}}.items():  # fmt: skip
        walks[name] = simulate("robust-step", record="full", **combined(nominal, values).kwargs)
    end = {name: np.concatenate([w.qpos[-1], w.qvel[-1]]) for name, w in walks.items()}
    assert not np.allclose(end["both"], end["push"]) and not np.allclose(end["both"], end["slope"])
    before = np.searchsorted(walks["both"].time, 1.5 - 1e-9)  # up to the push, "both" is the slope's walk
    assert np.array_equal(walks["both"].qpos[:before], walks["slope"].qpos[:before])


def test_the_push_and_the_floor_step_go_where_the_walk_without_them_puts_their_phase():
    sim = SimConfig.for_gains("robust-step")
    c = SamplingConfig(samples=1, push_steps=(2, 3), **{**OFF, "slopes": (1.0, 1.0), "push_impulses": (2.0, 2.0),
                                                        "floor_steps": (-0.01, -0.01)})  # fmt: skip
    (s,) = draw(c)
    runner = SampleRunner("robust-step", sim, 4.0)
    first = simulate("robust-step", record="fitness", **runner.base(s).kwargs)
    scenario, placed = runner.scenario(s)
    t_k, period, x_k, length = step_at(first, s.push_at[0])
    assert placed["push_placed"] and scenario.push == (pytest.approx(t_k + s.push_at[1] * period), s.values["push"])
    _, _, x_k, length = step_at(first, s.floor_step_at[0])
    assert placed["floor_step_placed"] and scenario.slope_deg == 1.0
    assert scenario.terrain.floor_steps == ((pytest.approx(x_k + sim.robot.toe_offset + s.floor_step_at[1] * length), -0.01),)
    # a push alone (no floor step) is placed too, on the same first walk (its base is the same: slope 1 only)
    (alone,) = draw(SamplingConfig(samples=1, push_steps=(2, 3), **{**OFF, "slopes": (1.0, 1.0), "push_impulses": (2.0, 2.0)}))
    assert alone.push_at == s.push_at and alone.floor_step_at is None
    pushed, placed = runner.scenario(alone, first)
    assert placed == {"push_placed": True, "push_time_s": scenario.push[0], "first_walk_steps": first.summary["steps"]}
    assert pushed.push == scenario.push and pushed.terrain is None  # flat ground: no floor step


# --- the referee ----------------------------------------------------------------------------


@pytest.mark.slow  # a process pool's start (~5 s on a loaded 2-core machine)
def test_verdicts_are_the_same_with_serial_and_process_executors():
    c = SamplingConfig(samples=4, seed=1, push_steps=(1, 2), start_speeds=(0.6, 0.9))
    serial = sampled("robust-step", c, duration=3.0, executor="serial").to_dict()
    process = sampled("robust-step", c, duration=3.0, executor="process", workers=2).to_dict()
    assert serial == process
    assert any(x.get("push_placed") for x in serial["samples"]) and len({x["survived"] for x in serial["samples"]}) == 2
    s = serial["sampled"]
    assert s["samples"] == 4 and s["survived"] == sum(x["survived"] for x in serial["samples"])
    assert s["interval"] == list(clopper_pearson(s["survived"], 4))
    for name, f in s["factors"].items():  # every placed sample is in one half of each factor
        assert f["lower"]["n"] + f["upper"]["n"] <= 4, name
        assert f["lower"]["survived"] + f["upper"]["survived"] <= s["survived"], name
    assert s["factors"]["slope"]["lower"]["n"] + s["factors"]["slope"]["upper"]["n"] == 4


def test_format_names_the_fraction_interval_and_factors():
    c = SamplingConfig(samples=2, push_steps=(1, 1), **{**OFF, "slopes": (-1.0, 1.0)})
    text = format_sampled(sampled("robust-step", c, duration=2.0, executor="serial"))
    assert "of 2 survive" in text and "95 % interval" in text and "slope" in text


# --- bad input ------------------------------------------------------------------------------


@pytest.mark.parametrize("table, fragment", [
    ("slopes = [3, -3]", "sampling.slopes must be [low, high] with low <= high, got [3, -3]"),
    ("frictions = [0, 1]", "sampling.frictions must be > 0, got 0"),
    ("slopes = 2", "sampling.slopes must be a range [low, high] or \"none\""),
    ("push_impulses = [-1, 3]", "sampling.push_impulses is a range of push magnitudes"),
    ("push_steps = \"none\"", "sampling.push_steps cannot be switched off"),
    ("rough_heights = [0, 0.5]", "sampling.rough_heights is a rough ground's height"),
    ("samples = 0", "sampling.samples must be an integer >= 1"),
    ("colour = 1", "unknown sampling key 'colour'"),
])  # fmt: skip
def test_bad_sampling_tables_are_one_line_errors(capfd, tmp_path, table, fragment):
    config = tmp_path / "s.toml"
    config.write_text(f"[sampling]\n{table}\n")
    assert_one_line_error(run_main(capfd, "robustness", "--config", config), fragment)


@pytest.mark.parametrize("args, fragment", [
    (("--sample", "0"), "--sample is how many random scenarios to walk, an integer >= 1, got 0"),
    (("--sample", "3", "--sample-seed", "-1"), "--sample-seed must be an integer >= 0, got -1"),
    (("--sample-seed", "4"), "give --sample N too"),
    (("--sample", "3", "--slopes", "1"), "--slopes sets up the one-axis grid"),
    (("--sample", "3", "--speeds", "0.6,0.7"), "--speeds sets up the one-axis grid"),
])  # fmt: skip
def test_bad_sample_flags_are_one_line_errors(capfd, args, fragment):
    assert_one_line_error(run_main(capfd, "robustness", *args), fragment)


def test_out_writes_the_sampled_result_and_the_report_shows_it(capfd, tmp_path):
    out = tmp_path / "run"
    proc = run_main(capfd, "robustness", "--gains", "robust-step", "--sample", "2", "--duration", "2", "--executor", "serial",
                    "--out", out)  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    import json

    data = json.loads((out / "robustness.json").read_text())
    assert data["sampled"]["samples"] == 2 and len(data["samples"]) == 2 and data["nominal"]["survived"] in (True, False)
    assert data["sampled"]["interval"] == list(clopper_pearson(data["sampled"]["survived"], 2))
    page = (out / "report.html").read_text()
    assert f"{data['sampled']['survived']} of 2 random scenarios survive" in page and "Random scenarios" in page


def test_breakdown_counts_halves_by_hand_and_the_clearest_difference_hurts_most():
    from biped.experiments.sampling import Sample, breakdown, hurts_most

    c = SamplingConfig(**{**OFF, "slopes": (-2.0, 2.0), "frictions": (0.5, 1.1)})
    # slope: 10 uphill samples survive, 10 downhill fall; friction: no relation (alternating)
    samples = [(Sample(i, {"slope": (-1.5 if i < 10 else 1.5), "friction": 0.6 if i % 2 else 1.0}), {"survived": i >= 10})
               for i in range(20)]  # fmt: skip
    f = breakdown(c, samples, {"slope": 0.0, "friction": 0.8})
    assert (f["slope"]["lower"]["n"], f["slope"]["lower"]["survived"], f["slope"]["upper"]["survived"]) == (10, 0, 10)
    assert f["slope"]["fisher_p"] == pytest.approx(2 / math.comb(20, 10))  # the two tables as extreme as this one
    assert (f["friction"]["lower"]["survived"], f["friction"]["upper"]["survived"]) == (5, 5)
    assert f["slope off nominal"]["upper"]["n"] == 20 and f["slope off nominal"]["lower"]["n"] == 0  # |1.5| > 2/2
    assert f["friction off nominal"]["upper"]["n"] == 20  # |0.6 - 0.8| = |1.0 - 0.8| = 0.2, beyond half of 0.3
    assert hurts_most(f) == ("slope", "lower")
    # the fractions, their difference (upper - lower) and Fisher's p by hand
    assert (f["slope"]["lower"]["fraction"], f["slope"]["upper"]["fraction"], f["slope"]["difference"]) == (0.0, 1.0, 1.0)
    assert (f["friction"]["lower"]["fraction"], f["friction"]["upper"]["fraction"]) == (0.5, 0.5)
    assert f["friction"]["difference"] == 0.0 and f["friction"]["fisher_p"] == 1.0  # 5 of 10 against 5 of 10
    assert f["slope off nominal"]["fisher_p"] is None and f["slope off nominal"]["difference"] is None  # an empty half


def test_breakdown_of_pushes_and_ranges_at_or_around_nominal_by_hand():
    """A zero-width range has no row; a range with nominal at an end has no "off nominal" row; friction's
    0.5-1.2 around 0.8 parts at half its larger distance (0.4 / 2); the push step parts at the middle of
    push_steps (7.5); a value at the split is in the upper half; a sample whose push was not placed (or
    not known placed) is in no push row; the smallest p hurts most."""
    from biped.experiments.sampling import Sample, breakdown, hurts_most

    c = SamplingConfig(**{**OFF, "push_impulses": (2.5, 4.0), "slopes": (1.0, 1.0), "frictions": (0.5, 1.2),
                          "mass_changes": (0.0, 20.0), "motor_strength_changes": (-20.0, 0.0)})  # fmt: skip
    rows = [  # push, (k, phase), friction, mass, motor, result
        (3.0, (5, 0.2), 0.85, 5.0, -10.0, {"survived": True, "push_placed": True}),
        (-3.5, (10, 0.5), 1.1, 15.0, -5.0, {"survived": False, "push_placed": True}),
        (4.0, (7, 0.9), 0.5, 5.0, -15.0, {"survived": False, "push_placed": False}),
        (-2.6, (8, 0.1), 0.8, 15.0, -20.0, {"survived": True}),
    ]
    samples = [(Sample(i, {"slope": 1.0, "friction": fr, "mass": m, "motor_strength": ms, "push": push}, at), res)
               for i, (push, at, fr, m, ms, res) in enumerate(rows)]  # fmt: skip
    f = breakdown(c, samples, {"slope": 0.0, "friction": 0.8, "mass": 0.0, "motor_strength": 0.0})
    assert "slope" not in f and "mass off nominal" not in f and "motor_strength off nominal" not in f
    off = f["friction off nominal"]
    assert (off["split"], off["range"], off["lower"]["half"]) == (pytest.approx(0.2), [0.0, pytest.approx(0.4)], "within 0.2 of 0.8")
    assert [(off[h]["n"], off[h]["survived"]) for h in ("lower", "upper")] == [(2, 2), (2, 0)]  # 0.85 and 0.8 within
    assert f["push step"]["split"] == 7.5 and f["push step"]["range"] == [5, 10]
    for name in ("push magnitude", "push direction", "push phase", "push step"):  # the first two samples alone
        assert f[name]["lower"]["n"] + f[name]["upper"]["n"] == 2, name
    assert f["push phase"]["upper"] == {"half": "phase >= 0.5", "n": 1, "survived": 0, "fraction": 0.0}  # at 0.5
    assert f["friction"]["upper"]["n"] == 2  # 0.85, at the midpoint, and 1.1
    assert off["fisher_p"] == pytest.approx(1 / 3) and f["push phase"]["fisher_p"] == 1.0
    assert hurts_most(f) == ("friction off nominal", "upper")


def test_a_sample_whose_push_cannot_be_placed_is_its_walk_without_it():
    from biped.experiments.robustness import outcome

    (s,) = draw(SamplingConfig(samples=1))  # seed 0, sample 0: a 1.12 m/s start that robust-step falls from at once
    runner = SampleRunner("robust-step", SimConfig.for_gains("robust-step"), 3.0)
    result = runner(s)
    assert result["push_placed"] is False and result["floor_step_placed"] is False and not result["survived"]
    walk = simulate("robust-step", record="fitness", **runner.base(s).kwargs)
    assert {k: result[k] for k in outcome(walk, 3.0)} == outcome(walk, 3.0)


def test_a_walk_that_places_nothing_is_walked_once(monkeypatch):
    """The module doc: a sample costs two walks, one when neither its push nor its floor step could be placed
    (sample 0 of the default draw, its floor step off: a push in step 6 of a walk that falls at once)."""
    import biped.sim.simulate as simulate_module

    (s,) = draw(SamplingConfig(samples=1, floor_steps="none"))
    assert "push" in s.values and "floor_step" not in s.values
    walks = []
    monkeypatch.setattr(simulate_module, "simulate", lambda *a, **k: walks.append(k) or simulate(*a, **k))
    result = SampleRunner("robust-step", SimConfig.for_gains("robust-step"), 3.0)(s)
    assert result["push_placed"] is False and "floor_step_placed" not in result and len(walks) == 1


def test_a_zero_push_magnitude_is_allowed_and_pushes_nothing():
    c = SamplingConfig(samples=3, **{**OFF, "push_impulses": (0.0, 0.0)})
    assert c.push_impulses == (0.0, 0.0)
    assert all(s.values == {} and s.push_at is None for s in draw(c))
    flat = draw(SamplingConfig(samples=3, **{**OFF, "rough_heights": (0.0, 0.0)}))  # a rough height of 0 is no rough ground
    assert all(s.values == {} and s.rough_seed is None for s in flat)
    with pytest.raises(BipedError, match="duration must be > 0 s, got 0"):
        sampled("robust-step", SamplingConfig(samples=1, **OFF), duration=0.0, executor="serial")
    assert SamplingConfig(push_impulses=(0.0, 3.0)).push_impulses == (0.0, 3.0)


def test_format_lists_each_failed_sample_with_its_fall_reason():
    from biped.experiments.sampling import Sample, SampledResult

    failed = {"survived": False, "fell": True, "fall_reason": "torso fell", "balance_time_s": 1.25}
    stopped = {"survived": False, "fell": False, "fall_reason": None, "balance_time_s": 20.0, "push_placed": False}
    result = SampledResult(SamplingConfig(samples=3, **OFF), 20.0, {"survived": True, "steps": 30, "distance_m": 12.0},
                           [(Sample(0, {"slope": 2.0}), failed), (Sample(1, {}), stopped), (Sample(2, {}), {"survived": True})],
                           1, (0.01, 0.9), {})  # fmt: skip
    text = format_sampled(result)
    assert "1 of 3 survive (33.3 %)" in text
    assert "#0    torso fell at 1.25 s: slope +2\n" in text  # no push: nothing said of its placing
    assert "#1    stopped at 20.00 s:  (push not placed" in text and "#2" not in text and "more" not in text
    assert "more" not in format_sampled(result, failures=2)  # as many failures as listed: none left out
    assert format_sampled(result, failures=1).endswith("    ... and 1 more")


@pytest.mark.parametrize("samples", [10_001, 10**9])
def test_more_than_10000_samples_are_refused(samples):
    """--sample 1000000000 walked for ever."""
    from biped.errors import BipedError
    from biped.experiments.sampling import MAX_SAMPLES, SamplingConfig

    with pytest.raises(BipedError, match=rf"sampling.samples \(--sample\) must be at most 10,000 \(50 times the default 200\), got {samples:,}"):
        SamplingConfig(samples=samples)
    assert SamplingConfig(samples=MAX_SAMPLES).samples == 10_000


#: The referee's default ranges, each as its docstring states it (issue 17's targets, harder than training's).
DEFAULT_RANGES = [
    ("push_impulses", (2.5, 4.0), "2.5-4 N s, up to issue 17's +-4 N s"),
    ("push_steps", (5, 10), "exchanges 5-10, after the start's transient"),
    ("slopes", (-3.0, 3.0), "+-3 degrees, inside training's +-3.5"),
    ("start_speeds", (0.3, 1.2), "issue 17's 0.3-1.2 m/s"),
    ("mass_changes", (-20.0, 20.0), "+-20 %, twice training's +-10 %"),
    ("torso_mass_changes", (-20.0, 20.0), "+-20 % payload"),
    ("frictions", (0.5, 1.2), "0.5-1.2 around the robot's 0.8"),
    ("motor_strength_changes", (-20.0, 0.0), "0 to -20 %, a low battery"),
    ("rough_heights", (0.0, 0.01), "up to issue 17's +-1 cm"),
    ("floor_steps", (-0.03, 0.015), "issue 17's -3 cm down to +1.5 cm up"),
]


@pytest.mark.parametrize("key, value, why", DEFAULT_RANGES, ids=[k for k, _, _ in DEFAULT_RANGES])
def test_the_default_ranges_are_the_documented_ones(key, value, why):
    assert SamplingConfig().ranges()[key] == list(value), f"sampling.{key} is no longer {value} ({why})"


def test_the_draws_are_the_ones_the_published_samples_were_walked_with():
    """Sample i of seed s is the same in every version: a sampled result (research notes' "90 of 200") can be
    walked again.  The first sample of the default seed, value by value."""
    first = draw(SamplingConfig(samples=1))[0].to_dict()
    assert first == pytest.approx({
        "index": 0, "slope": 1.879621435201635, "start_speed": 1.1214800195499495, "mass": 4.265431030687196,
        "torso_mass": 9.179862439359937, "friction": 0.880537494025796, "motor_strength": -1.2985515242446368,
        "push": 3.4554425309821815, "rough": 0.008158535541215322, "floor_step": -0.029876767492343335,
        "push_step": 6, "push_phase": 0.016527635528529094, "floor_step_step": 7,
        "floor_step_phase": 0.033585575305464355, "rough_seed": 88948998}, rel=1e-12)  # fmt: skip


def test_a_sample_names_where_its_push_and_floor_step_go_only_when_it_has_them():
    from biped.experiments.sampling import Sample

    assert Sample(0, {}).to_dict() == {"index": 0}
    assert Sample(3, {"push": 2.0}, push_at=(6, 0.25)).to_dict() == {"index": 3, "push": 2.0, "push_step": 6,
                                                                      "push_phase": 0.25}  # fmt: skip
