"""The MFPT estimator (biped/analysis/metastability.py) on walkers whose answer is known."""

import json
import math

import numpy as np
import pytest

from biped.analysis import metastability as ms
from biped.errors import BipedError

# --- the interval by hand -------------------------------------------------------------------


def test_clopper_pearson_one_of_ten_matches_the_table():
    # the textbook exact 95 % interval for 1 success in 10 trials: 0.0025 .. 0.4450
    low, high = ms.hazard_interval(1, 10)
    assert low == pytest.approx(0.002529, abs=1e-6)
    assert high == pytest.approx(0.445016, abs=1e-6)


def test_no_fall_is_a_one_sided_bound_the_rule_of_three():
    low, high = ms.hazard_interval(0, 3000)
    assert low == 0.0
    assert high == pytest.approx(1 - 0.05 ** (1 / 3000), rel=1e-12)
    assert high == pytest.approx(-math.log(0.05) / 3000, rel=1e-3)  # the rule of three: -ln 0.05 = 2.996
    e = ms.mfpt_from_counts(0, 3000, 10, censored=True)
    assert e.estimate == math.inf and e.high == math.inf
    assert e.low == pytest.approx(1 / high)
    assert e.lower_bound_only
    assert str(e).startswith("MFPT >= 1001 steps (one-sided 95 % bound; 10 walks, 0 falls")


def test_every_walk_falling_on_its_first_step_is_an_mfpt_of_one():
    steps, fell = np.zeros(8, dtype=int), np.ones(8, dtype=bool)
    e = ms.estimate_mfpt(steps, fell)
    assert (e.estimate, e.low, e.falls, e.steps, e.censored) == (1.0, 1.0, 8, 8, False)
    # the upper end: p_low solves p^8 = 0.025
    assert e.high == pytest.approx(1 / 0.025 ** (1 / 8), rel=1e-9)


def test_steps_at_risk_by_hand_with_a_warmup():
    # walks: fell after 1 (a start fall with K = 3), fell after 3 (1 trial), fell after 10 (8), walked 20 (17),
    # walked 2 (0: stopped in its warm-up)
    e = ms.estimate_mfpt([1, 3, 10, 20, 2], [True, True, True, False, False], warmup=3)
    assert (e.falls, e.steps, e.episodes, e.start_falls, e.censored) == (2, 26, 5, 1, True)
    assert e.estimate == 13.0 and e.hazard == pytest.approx(2 / 26)
    assert "after the first 3 of each, 1 start falls" in str(e)
    # without a warm-up every step is at risk: 2 + 4 + 11 + 20 + 2
    e0 = ms.estimate_mfpt([1, 3, 10, 20, 2], [True, True, True, False, False])
    assert (e0.falls, e0.steps) == (3, 39)


def test_the_estimates_defaults_are_walks_that_all_fell_with_no_warmup():
    """MFPTEstimate's defaults (not censored, no warm-up, no start fall, 95 %) are what estimate_mfpt
    reports for walks that all fell: 3 walks, 2 + 3 + 4 completed steps, so 12 step-trials and MFPT 4."""
    e = ms.estimate_mfpt([2, 3, 4], [True, True, True])
    assert e == ms.MFPTEstimate(4.0, e.low, e.high, falls=3, steps=12, episodes=3)
    assert not e.censored and e.to_dict()["censored"] is False


def test_no_step_at_risk_says_so():
    e = ms.estimate_mfpt([0, 1], [True, True], warmup=5)
    assert math.isnan(e.estimate) and e.steps == 0 and e.start_falls == 2
    assert str(e).startswith("MFPT unknown: no step at risk (2 walks, 0 falls")
    assert e.to_dict()["estimate"] is None
    assert not e.lower_bound_only and e.to_dict()["lower_bound_only"] is False  # no fall, but no step either: no bound


def test_printed_ends_round_outward():
    assert [ms.format_steps(x, math.floor) for x in (34.69, 5.999, 0.1234, 100.9, math.inf)] == ["34.6", "5.99", "0.123", "100", "inf"]
    assert [ms.format_steps(x, math.ceil) for x in (34.61, 5.001, 100.1)] == ["34.7", "5.01", "101"]
    assert ms.format_steps(19.25) == "19.2" and ms.format_steps(1.0) == "1"
    assert ms.format_steps(0.0, math.floor) == "0"  # a lower end of no steps: no log10 of 0


@pytest.mark.parametrize("confidence", [0.0, 1.0, -0.5, 1.5])
def test_a_confidence_outside_the_open_unit_interval_is_refused(confidence):
    with pytest.raises(BipedError, match=r"confidence must lie in \(0, 1\), got"):
        ms.estimate_mfpt([20, 30], [True, True], confidence=confidence)


def test_to_dict_is_json_with_none_for_no_bound():
    e = ms.estimate_mfpt([50, 100], [False, False])
    d = json.loads(json.dumps(e.to_dict(), allow_nan=False))
    assert d["estimate"] is None and d["high"] is None and d["lower_bound_only"] is True
    assert d["low"] == pytest.approx(e.low) and d["summary"] == str(e)


@pytest.mark.parametrize(
    "args, kwargs, message",
    [
        (([1, 2], [True]), {}, "steps and fell must be two lists of one length"),
        (([], []), {}, "no walks"),
        (([1.5], [True]), {}, "steps must be integers >= 0"),
        (([-1], [True]), {}, "steps must be integers >= 0"),
        (([1], [1]), {}, "fell must be booleans"),
        (([1], [True]), {"warmup": -1}, "warmup must be an integer >= 0"),
        (([1], [True]), {"confidence": 1.0}, "confidence must lie in (0, 1)"),
    ],
)
def test_bad_walks_are_one_line_errors(args, kwargs, message):
    with pytest.raises(BipedError, match=message.replace("(", r"\(").replace(")", r"\)")):
        ms.estimate_mfpt(*args, **kwargs)


def test_more_falls_than_steps_is_refused():
    with pytest.raises(BipedError, match=r"falls \(3\) cannot exceed the steps at risk \(2\)"):
        ms.hazard_interval(3, 2)


# --- synthetic geometric walkers: coverage and bias -----------------------------------------


@pytest.mark.parametrize("p, walks, horizon", [(0.01, 20, 300), (0.002, 30, 1000), (0.2, 5, 10)])
def test_the_interval_covers_a_known_mfpt_and_the_estimate_is_nearly_unbiased(p, walks, horizon):
    """Geometric steps-to-fall with known p, censored at ``horizon``: over 800 experiments the 95 %
    interval holds 1/p in >= 93.5 % of them (the binomial SE of 95 % over 800 is 0.8 %), and the mean
    estimate (experiments with a fall) is within 8 % of 1/p (the ratio estimator's small-sample bias)."""
    rng = np.random.default_rng(17)
    hits, estimates = 0, []
    for _ in range(800):
        t = rng.geometric(p, size=walks)  # the falling step, 1-based
        fell = t <= horizon
        e = ms.estimate_mfpt(np.where(fell, t - 1, horizon), fell)
        hits += e.low <= 1 / p <= e.high
        if e.falls:
            estimates.append(e.estimate)
    assert hits / 800 >= 0.935
    assert np.mean(estimates) * p == pytest.approx(1.0, abs=0.08)


def test_a_warmup_keeps_the_geometric_hazard():
    """A walker that falls at hazard 0.3 in its first 5 steps and 0.01 after: K = 5 recovers 1/0.01."""
    rng = np.random.default_rng(3)
    n = 4000
    early = rng.geometric(0.3, size=n)
    t = np.where(early <= 5, early, 5 + rng.geometric(0.01, size=n))
    fell = t <= 400
    steps = np.where(fell, t - 1, 400)
    e = ms.estimate_mfpt(steps, fell, warmup=5)
    assert e.low <= 100 <= e.high
    assert e.start_falls == int(np.sum(early <= 5))
    assert ms.estimate_mfpt(steps, fell).high < 100  # without it the start's falls bias it down


def test_the_constant_hazard_test_by_hand():
    # trials at risk 2, 4, 11, 20, 2 (see above): walks at risk per step 5, 5, 3, 3, 2 x 7, 1 x 9, cumulative
    # 5, 10, 13, 16, 18, 20 ...: half of 39 is reached at step 6; early: min(t, 6) summed = 20, 2 falls
    t = ms.constant_hazard_test([1, 3, 10, 20, 2], [True, True, True, False, False])
    assert (t.split, t.early_falls, t.early_steps, t.late_falls, t.late_steps) == (6, 2, 20, 1, 19)
    from scipy.stats import binomtest

    assert t.p_value == pytest.approx(binomtest(2, 3, 20 / 39).pvalue)
    assert str(t) == "constant hazard: falls per step 2/20 in steps 1-6 at risk, 1/19 after; p = 1"
    assert ms.constant_hazard_test([5, 9], [False, False]).p_value == 1.0
    # trials 3, 6, 5: at risk 3, 3, 3, 2, 2, 1, cumulative 3, 6, 9 ...: half of 14 at step 3, where the first
    # walk falls: a fall on the split step is an early one (steps 1 .. c)
    t = ms.constant_hazard_test([2, 5, 5], [True, True, False])
    assert (t.split, t.early_falls, t.early_steps, t.late_falls, t.late_steps) == (3, 1, 9, 1, 5)


def test_the_constant_hazard_test_of_no_step_at_risk_is_all_zero_counts_and_p_1():
    # walks of 0 steps, and walks that all fell in the warm-up (start falls): nothing at risk to compare
    empty = ms.HazardTest(0, 0, 0, 0, 0, 1.0)
    assert ms.constant_hazard_test([0, 0], [False, False]) == empty
    assert ms.constant_hazard_test([1, 2], [True, True], warmup=5) == empty
    assert str(empty) == "constant hazard: falls per step - in steps 1-0 at risk, - after; p = 1"


def test_the_constant_hazard_test_holds_its_level_and_finds_a_start_transient():
    rng = np.random.default_rng(11)
    rejected = 0
    for _ in range(600):
        t = rng.geometric(0.02, size=20)
        fell = t <= 200
        rejected += ms.constant_hazard_test(np.where(fell, t - 1, 200), fell).p_value < 0.05
    assert rejected / 600 <= 0.07  # a 5 % test, conservative (binomial SE 0.9 %)
    early = rng.geometric(0.3, size=400)
    t = np.where(early <= 5, early, 5 + rng.geometric(0.01, size=400))
    fell = t <= 400
    steps = np.where(fell, t - 1, 400)
    assert ms.constant_hazard_test(steps, fell).p_value < 1e-6  # the start's hazard, not discarded
    assert ms.constant_hazard_test(steps, fell, warmup=5).p_value > 0.01  # discarded


# --- a Markov chain with an absorbing state: MFPT = (I - Q)^-1 1 ----------------------------


def _noisy_return_map(n=41, a=0.6, sigma=0.35):
    """x' = a x + N(0, sigma^2) on [-1, 1] cut into n cells; leaving [-1, 1] is the fall."""
    edges = np.linspace(-1, 1, n + 1)
    centers = (edges[:-1] + edges[1:]) / 2
    from scipy.stats import norm

    cdf = norm.cdf((edges[None, :] - a * centers[:, None]) / sigma)
    return np.diff(cdf, axis=1), centers


def test_mfpt_of_a_one_state_chain_is_one_over_p():
    assert ms.mfpt_of_chain([[0.99]]) == pytest.approx([100.0])
    lam, dist = ms.quasi_stationary([[0.99]])
    assert lam == pytest.approx(0.99) and dist == pytest.approx([1.0])


def test_a_symmetric_two_state_chain_by_hand():
    """Q = [[0.6, 0.3], [0.3, 0.6]]: every state falls with 0.1 a step, so the MFPT is 10 from either, the
    largest eigenvalue 0.9 (1 / (1 - 0.9) = 10 again) and the quasi-stationary distribution (1/2, 1/2)."""
    q = [[0.6, 0.3], [0.3, 0.6]]
    assert ms.mfpt_of_chain(q) == pytest.approx([10.0, 10.0], rel=1e-12)
    lam, dist = ms.quasi_stationary(q)
    assert lam == pytest.approx(0.9, rel=1e-12)
    assert dist == pytest.approx([0.5, 0.5], rel=1e-12)  # a distribution: sums to 1, not the unit-norm eigenvector


def test_mfpt_of_chain_solves_the_first_step_equation():
    q, _ = _noisy_return_map()
    m = ms.mfpt_of_chain(q)
    np.testing.assert_allclose(m, 1 + q @ m, rtol=1e-12)  # one step, then the MFPT from where it lands
    assert m.max() > 20 and np.argmax(m) in (19, 20, 21)  # longest from the centre


def test_monte_carlo_over_the_chain_matches_the_exact_mfpt():
    q, _ = _noisy_return_map()
    exact = ms.mfpt_of_chain(q)[20]  # from the centre cell
    steps, fell = ms.first_passage_times(q, 20, episodes=3000, horizon=100_000, rng=np.random.default_rng(5))
    assert fell.all()
    e = ms.estimate_mfpt(steps, fell)
    assert e.low <= exact <= e.high
    se = (steps + 1).std() / math.sqrt(steps.size)
    assert abs(e.estimate - exact) < 3 * se  # no censoring: steps / falls is the sample mean of T


def test_censored_walks_after_a_warmup_estimate_the_metastable_mfpt():
    """Walks of the chain censored at 200 steps, the first 10 discarded: the estimate is the
    quasi-stationary MFPT 1 / (1 - lambda) (the hazard once the start is forgotten)."""
    q, _ = _noisy_return_map()
    lam, _ = ms.quasi_stationary(q)
    metastable = 1 / (1 - lam)
    start = np.zeros(q.shape[0])
    start[5] = 1.0  # off-centre: a start transient to discard
    steps, fell = ms.first_passage_times(q, start, episodes=4000, horizon=200, rng=np.random.default_rng(8))
    assert not fell.all()
    e = ms.estimate_mfpt(steps, fell, warmup=10)
    assert e.censored and e.low <= metastable <= e.high
    assert e.estimate == pytest.approx(metastable, rel=0.05)


def test_a_chain_with_impossible_transitions_is_a_chain():
    # 0 -> 1 surely, 1 falls with 0.5 or stays: from 1, 2 steps; from 0, one more (zeros are probabilities too)
    assert ms.mfpt_of_chain([[0.0, 1.0], [0.0, 0.5]]) == pytest.approx([3.0, 2.0])


def test_a_chain_that_never_falls_is_refused():
    with pytest.raises(BipedError, match="I - Q is singular"):
        ms.mfpt_of_chain([[1.0, 0.0], [0.0, 0.5]])
    with pytest.raises(BipedError, match="rows sum to <= 1"):
        ms.mfpt_of_chain([[0.7, 0.7], [0.0, 0.5]])
    for shape in ([[0.5, 0.2]], np.zeros((0, 0)), [0.5]):  # not square, empty, 1-D
        with pytest.raises(BipedError, match="Q must be a square"):
            ms.mfpt_of_chain(shape)
    with pytest.raises(BipedError, match="probabilities >= 0"):  # rows that sum to <= 1 through a negative entry
        ms.mfpt_of_chain([[0.5, -0.1], [0.0, 0.5]])
    with pytest.raises(BipedError, match="probabilities >= 0"):
        ms.first_passage_times([[1.2, -0.4], [0.0, 0.5]], 0, episodes=1, horizon=1, rng=np.random.default_rng(0))


# --- the robot on rough ground (biped/experiments/metastability.py) -------------------------


def test_mfpt_walks_count_the_steps_each_seed_walks_on_its_own_ground():
    """Two short walks of robust on +-1 cm: each walk is simulate on Terrain.rough(H, seed) from the
    warm-up's end (one definition), and the estimate is the estimator's on their steps."""
    import biped
    from biped.control.gains import load_gains
    from biped.experiments.metastability import MFPTConfig, RoughWalk, mfpt, rough_start
    from biped.sim.config import SimConfig
    from biped.sim.terrain import Terrain

    config = MFPTConfig(height=0.01, seeds=2, duration=10.0, warmup=5)
    r = mfpt("robust-v1", config, executor="serial")
    assert config.extent == 15.0 and r.extent == 15.0
    assert [w["seed"] for w in r.walks] == [0, 1]
    gains, sim = load_gains("robust-v1"), SimConfig.for_gains("robust-v1")
    assert r.start == rough_start(gains, sim, 5)[0]
    ground = Terrain.rough(0.01, seed=1, rough_extent=15.0, rough_start=r.start)
    assert RoughWalk(gains, sim, 0.01, 10.0, 15.0, r.start).terrain(1) == ground
    kwargs = {**sim.nominal().replace(duration=10.0, push=None).kwargs, "terrain": ground}
    direct = biped.simulate(gains, record="fitness", **kwargs).summary
    assert (r.walks[1]["steps"], r.walks[1]["fell"]) == (direct["steps"], direct["fell"])
    e = ms.estimate_mfpt([w["steps"] for w in r.walks], [w["fell"] for w in r.walks], warmup=5)
    assert (r.estimate.falls, r.estimate.steps, r.estimate.start_falls) == (e.falls, e.steps, 0)
    assert str(r).startswith("MFPT on ±0.01 m rough ground: ")
    assert f"2 walks, {e.falls} falls after the first 5 steps, 0 before" in str(r)
    d = json.loads(json.dumps(r.to_dict(), allow_nan=False))
    assert d["height_m"] == 0.01 and d["piece_length_m"] == 0.1 and len(d["walks"]) == 2
    assert r.hazard == ms.constant_hazard_test([w["steps"] for w in r.walks], [w["fell"] for w in r.walks], warmup=5)
    assert d["constant_hazard"]["summary"] == str(r.hazard)


def test_the_warmup_steps_are_on_flat_ground():
    """The rough ground begins TOE_CLEARANCE past the toe of the stance foot at the nominal walk's
    5th support exchange: the 5th stance foot stands on the flat and the 6th lands on rough ground."""
    import biped
    from biped.control.gains import load_gains
    from biped.experiments.metastability import TOE_CLEARANCE, rough_start
    from biped.sim.config import SimConfig

    gains, sim = load_gains("robust-v1"), SimConfig.for_gains("robust-v1")
    start, note = rough_start(gains, sim, 5)
    assert note == ""
    traj = biped.simulate(gains, duration=10.0, **{k: v for k, v in sim.nominal().kwargs.items() if k != "duration"})
    t = [st.time for st in traj.exchange_states]
    x = [traj.support_ankle_x[np.searchsorted(traj.time, tk - 1e-9)] for tk in t[:6]]
    assert start == pytest.approx(x[4] + sim.robot.toe_offset + TOE_CLEARANCE, abs=1e-12)
    assert x[4] + sim.robot.toe_offset < start < x[5] - sim.robot.heel_offset
    assert rough_start(gains, sim, 0) == (0.2, "")  # no warm-up: the first footfall is on rough ground


@pytest.mark.parametrize(
    "field, value, message",
    [
        ("height", 0.0, "rough height (--mfpt, [metastability] height) must be in (0, 0.1] m, got 0;"),
        ("height", 0.2, "rough height (--mfpt, [metastability] height) must be in (0, 0.1] m, got 0.2;"),
        ("height", float("nan"), "rough height (--mfpt, [metastability] height) must be finite"),
        ("seeds", 0, "seeds (--mfpt-seeds, [metastability] seeds) must be an integer >= 1"),
        ("duration", 601.0, "walk duration (--mfpt-duration, [metastability] duration) 601 s is more than the 600 s"),
        ("warmup", -1, "warm-up steps (--mfpt-warmup, [metastability] warmup) must be an integer >= 0"),
    ],
)
def test_bad_mfpt_settings_are_one_line_errors(field, value, message):
    import re

    from biped.experiments.metastability import MFPTConfig

    with pytest.raises(BipedError, match=re.escape(message)):
        MFPTConfig(**{field: value})


def test_the_height_bound_is_inclusive_and_the_rough_ground_reaches_1_5_m_per_s_of_walk():
    from biped.experiments.metastability import REACH_SPEED, MFPTConfig
    from biped.sim.terrain import MAX_REACH, MAX_ROUGH_HEIGHT, Terrain

    assert MFPTConfig(height=MAX_ROUGH_HEIGHT).height == MAX_ROUGH_HEIGHT  # (0, 0.1] m: 0.1 itself is allowed
    with pytest.raises(BipedError, match=r"must be in \(0, 0.1\] m, got 0.1001"):
        MFPTConfig(height=0.1001)
    assert MFPTConfig(duration=30.0).extent == math.ceil(REACH_SPEED * 30.0) == 45.0  # m: 1.5 m/s for 30 s
    longest = MFPTConfig(duration=600.0)
    assert REACH_SPEED * 600.0 == 900.0 < MAX_REACH - Terrain().rough_start
    assert longest.extent == 900.0  # the longest walk's ground stays within the terrain's reach


def test_a_config_metastability_table_is_checked_and_read(tmp_path):
    from biped.experiments.config import ExperimentConfig
    from biped.experiments.metastability import MFPTConfig

    good, typo = tmp_path / "good.toml", tmp_path / "typo.toml"
    good.write_text("[metastability]\nheight = 0.005\nseeds = 3\n")
    typo.write_text("[metastability]\nheigth = 0.005\n")
    assert ExperimentConfig.load(good).metastability == MFPTConfig(height=0.005, seeds=3)
    assert ExperimentConfig.load(None).metastability is None
    with pytest.raises(BipedError, match=r"unknown key 'heigth' in \[metastability\] of .*typo.toml; known: duration, height"):
        ExperimentConfig.load(typo)


def test_the_mfpt_line_of_walks_that_never_fell_is_a_bound():
    from biped.experiments.metastability import MetastabilityResult

    def line(steps, fell):
        e = ms.estimate_mfpt(steps, fell, warmup=5)
        return str(MetastabilityResult(0.01, 120.0, e, (), 180.0, 2.0))

    assert line([165, 170], [False, False]) == "MFPT on ±0.01 m rough ground: >= 108 steps (one-sided 95 % bound, 2 walks, none fell)"
    assert line([165, 3], [False, True]) == ("MFPT on ±0.01 m rough ground: >= 53.9 steps (one-sided 95 % bound, "
                                             "2 walks, 0 falls after the first 5 steps, 1 before)")  # fmt: skip
    # 191 step-trials, 1 fall: low 1 / beta.ppf(0.975, 2, 190) = 34.69 (printed down), high 1 / (1 - 0.975^(1/191)) = 7544.6 (up)
    assert line([165, 35], [False, True]) == ("MFPT on ±0.01 m rough ground: 191 steps (95 % interval 34.6–7545, "
                                              "2 walks, 1 falls after the first 5 steps, 0 before)")  # fmt: skip


def test_the_rough_ground_outlasts_the_walk():
    from biped.experiments.metastability import REACH_SPEED, MFPTConfig
    from biped.sim.terrain import MAX_REACH

    assert MFPTConfig(duration=120).extent == 180.0
    assert MFPTConfig(duration=600).extent == 900.0 <= MAX_REACH  # 1.5 m/s for the longest walk still fits
    assert REACH_SPEED > 1.2  # faster than the fastest start the referee tries


# --- biped robustness --mfpt ----------------------------------------------------------------


@pytest.mark.parametrize(
    "args, message",
    [
        (["--mfpt-seeds", "3"], "--mfpt-seeds sets up the MFPT on rough ground; give its height too, e.g. --mfpt 0.01"),
        (["--mfpt-only"], "--mfpt-only sets up the MFPT on rough ground"),
        (["--mfpt", "0.5"], "the MFPT's rough height (--mfpt, [metastability] height) must be in (0, 0.1] m, got 0.5"),
        (["--mfpt", "0.01", "--mfpt-seeds", "0"], "the MFPT's seeds (--mfpt-seeds, [metastability] seeds) must be an integer >= 1, got 0"),
        (["--mfpt", "0.01", "--mfpt-duration", "700"], "the MFPT's walk duration (--mfpt-duration, [metastability] duration) 700 s is more than the 600 s"),
        (["--mfpt", "0.01", "--mfpt-only", "--slopes", "1"], "--mfpt-only runs no grid; drop --slopes or --mfpt-only"),
    ],
)
def test_robustness_mfpt_flags_bad_input_is_one_line(capsys, args, message):
    from biped import cli

    code = cli.main(["robustness", "--gains", "robust-v1", *args])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and message in err[0], err


def test_a_bad_metastability_table_is_one_line(capsys, tmp_path):
    from biped import cli

    config = tmp_path / "bad.toml"
    config.write_text("[metastability]\nheight = 0.5\n")
    code = cli.main(["robustness", "--gains", "robust-v1", "--config", str(config)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "[metastability] height) must be in (0, 0.1] m, got 0.5" in err[0], err


@pytest.mark.slow
def test_robustness_mfpt_only_prints_and_writes_the_mfpt(capsys, tmp_path):
    from biped import cli

    config = tmp_path / "mfpt.toml"
    config.write_text("[metastability]\nheight = 0.02\nseeds = 5\nduration = 8\n")  # the flags go over it
    code = cli.main(["robustness", "--gains", "robust-v1", "--duration", "3", "--config", str(config), "--mfpt", "0.01",
                     "--mfpt-seeds", "2", "--mfpt-only", "--executor", "serial", "--out", str(tmp_path / "r")])
    out = capsys.readouterr().out
    assert code == 0
    line = next(s.strip() for s in out.splitlines() if s.strip().startswith("MFPT on"))
    assert line.startswith("MFPT on ±0.01 m rough ground: ") and "2 walks" in line
    saved = json.loads((tmp_path / "r" / "robustness.json").read_text())
    assert saved["metastability"]["summary"] == line
    assert saved["metastability"]["mfpt"]["episodes"] == 2 and saved["cases"] == []
    import html

    page = (tmp_path / "r" / "report.html").read_text()
    assert "<h3>Metastability</h3><p>" + html.escape(line) + "</p>" in page


@pytest.mark.parametrize("seeds", [1001, 10**9])
def test_more_than_1000_mfpt_seeds_are_refused_before_any_walk(seeds):
    """--mfpt-seeds 1000000000 built a list of a billion seeds (gigabytes) before its first walk."""
    from biped.experiments.metastability import MAX_SEEDS, MFPTConfig

    with pytest.raises(BipedError, match=rf"must be at most 1,000 \(50 times the default 20\), got {seeds:,}"):
        MFPTConfig(height=0.01, seeds=seeds)
    assert MFPTConfig(height=0.01, seeds=MAX_SEEDS).seeds == 1000
