"""Perturbed evaluations: pushes at step phases, the combination rules, early stop, and the episodes of every
candidate spread over the workers (biped/evaluate/episodes.py, objective.py, sim/config.py Perturbations)."""

import dataclasses
import math

import numpy as np
import pytest

from _cli import assert_one_line_error, run_main
from biped.control.gains import load_gains
from biped.criteria import Fitness, fall_at_start, fitness
from biped.errors import BipedError
from biped.evaluate import make_evaluator
from biped.evaluate.episodes import EpisodeRunner, SpreadEvaluation
from biped.evaluate.objective import GaitObjective, combine_fitness, combine_values
from biped.sim.config import EpisodeConfig, Perturbations, SimConfig
from biped.sim.simulate import simulate

PERTURBED = Perturbations(
    push_phases=(0.2, 0.7), push_impulses=(-2.0, 2.5), push_step=2, push_horizon=2.0,
    slopes=(1.5,), start_speeds=(0.6,), mass_changes=(10.0,), frictions=(0.5,),
)  # fmt: skip
SIM = SimConfig(episode=EpisodeConfig(duration=3.0), perturbations=PERTURBED)


def vectors():
    return [load_gains(name).to_vector() for name in ("walker", "learned", "p0")]


def test_a_push_at_a_step_phase_lands_in_that_phase():
    objective = GaitObjective(sim=SIM)
    nominal = simulate("walker", duration=3.0, record="full")
    k = PERTURBED.push_step
    t_k, t_next = nominal.exchange_states[k].time, nominal.exchange_states[k + 1].time
    plan = objective.plan()
    first = objective.episode(load_gains("walker").to_vector(), 0)
    for index, episode in enumerate(plan):
        if not episode.branches:
            continue
        state, (t_push, impulse) = objective.branch(first, episode)
        assert state.time == t_k and impulse == episode.impulse
        assert t_push == pytest.approx(t_k + episode.phase * (t_next - t_k), abs=1e-12)
        assert t_k <= t_push < t_next  # inside step k, at the phase meant
        pushed = simulate("walker", start=state, duration=2.0, push=(t_push, impulse), record="full")
        tick = int(np.searchsorted(pushed.time, t_push - 1e-9))  # the push's control tick: the torso speeds up there
        before, after = pushed.qvel[tick - 1, 0], pushed.qvel[min(tick + 2, pushed.time.size - 1), 0]
        assert np.sign(after - before) == np.sign(impulse)


@pytest.mark.slow
def test_the_spread_evaluation_is_the_objective_bit_for_bit_on_every_executor():
    objective = GaitObjective(sim=SIM)
    expected = [objective(v) for v in vectors()]
    for kind, workers in (("serial", None), ("process", 2), ("process", 1)):
        with make_evaluator(kind, EpisodeRunner(objective), workers=workers) as evaluator:
            got = SpreadEvaluation(evaluator, objective).map(vectors())
        for a, b in zip(expected, got):
            assert a["fitness"] == b["fitness"] and a["summary"] == b["summary"], kind
    labels = [e["label"] for e in expected[0]["summary"]["episodes"]]
    assert labels[0] == "nominal" and len(labels) == 1 + len(PERTURBED) == 1 + 4 + 4


@pytest.mark.slow
def test_early_stop_skips_a_fallen_candidates_episodes_and_changes_no_walker():
    full = GaitObjective(sim=SIM)
    stopping = GaitObjective(sim=dataclasses.replace(SIM, perturbations=dataclasses.replace(PERTURBED, early_stop=True)))
    walker, _, p0 = vectors()
    assert stopping(walker)["fitness"] == full(walker)["fitness"]  # walker does not fall in 3 s
    fallen = stopping(p0)  # p0 falls at 1.56 s: every perturbed episode scores as a fall at its start
    assert all(e["not_run"] and e["fell"] for e in fallen["summary"]["episodes"][1:])
    nominal = fitness(simulate("p0", duration=3.0, record="fitness"))
    worst = fall_at_start()
    n = len(fallen["summary"]["episodes"])
    assert fallen["fitness"]["F_t"] == pytest.approx((nominal.F_t + (n - 1) * worst.F_t) / n, abs=1e-12)
    assert fallen["fitness"]["F_t"] < full(p0)["fitness"]["F_t"]  # falling never spares a candidate its episodes
    with make_evaluator("process", EpisodeRunner(stopping), workers=2) as evaluator:
        spread = SpreadEvaluation(evaluator, stopping).map([walker, p0])
    assert [r["fitness"] for r in spread] == [stopping(walker)["fitness"], fallen["fitness"]]


def _f(t):
    return Fitness(**{name: (t if name in ('F_l', 'F_b', 'F_e', 'F_c', 'F_t') else 0.0) for name in Fitness._fields})


def test_the_combination_rules():
    scores = [_f(3.0), _f(-1.0), _f(2.0), _f(0.0)]
    assert combine_fitness(scores, "mean", 0.25).F_t == pytest.approx(1.0)
    assert combine_fitness(scores, "min", 0.25).F_t == -1.0
    assert combine_fitness(scores, "cvar", 0.25).F_t == -1.0  # the worst quarter: one episode
    assert combine_fitness(scores, "cvar", 0.5).F_t == pytest.approx(-0.5)  # the worst half: -1 and 0
    assert combine_fitness(scores, "cvar", 1.0).F_t == pytest.approx(1.0)  # everything: the mean
    assert combine_fitness(scores, "cvar", 0.3).F_t == pytest.approx(-0.5)  # ceil(0.3 * 4) = 2 episodes
    cvar = GaitObjective(sim=dataclasses.replace(SIM, perturbations=dataclasses.replace(PERTURBED, combine="cvar",
                                                                                         cvar_alpha=0.2)))  # fmt: skip
    record = cvar(load_gains("walker").to_vector())
    each = sorted(e["F_t"] for e in record["summary"]["episodes"])
    assert record["fitness"]["F_t"] == pytest.approx(np.mean(each[: math.ceil(0.2 * len(each))]))


@pytest.mark.slow
def test_combined_balance_takes_every_other_criterion_from_the_nominal_walk():
    weights, config = (1.0, 2.0, 0.5, 0.25), dataclasses.replace(GaitObjective().fitness, speed_weight=0.3,
                                                                 transport_weight=1.0, target_speed=0.6)  # fmt: skip
    walker = load_gains("walker").to_vector()
    for rule, alpha in (("mean", 0.25), ("min", 0.25), ("cvar", 0.4)):
        perturbations = dataclasses.replace(PERTURBED, combine=rule, cvar_alpha=alpha)
        every = GaitObjective(sim=dataclasses.replace(SIM, perturbations=perturbations), weights=weights, fitness=config)
        balance = GaitObjective(sim=dataclasses.replace(SIM, perturbations=dataclasses.replace(perturbations,
                                combined="balance")), weights=weights, fitness=config)  # fmt: skip
        got, all_rule = balance(walker), every(walker)
        assert got["summary"] == all_rule["summary"]  # the same episodes, combined otherwise
        nominal = fitness(simulate("walker", duration=3.0, record="fitness"), weights=weights, config=config)
        plan, first = balance.plan(), balance.episode(walker, 0)
        assert [e.label for e in plan] == [e["label"] for e in got["summary"]["episodes"]]
        balances = [balance.episode(walker, index, *(balance.branch(first, episode) if episode.branches else ()))
                    ["fitness"].F_b for index, episode in enumerate(plan)]  # fmt: skip
        ordered = sorted(balances)
        f_b = {"mean": np.mean(balances), "min": ordered[0], "cvar": np.mean(ordered[: math.ceil(alpha * len(ordered))])}[rule]
        f = got["fitness"]
        assert f["F_b"] == pytest.approx(f_b, abs=1e-12)
        for name in ("F_l", "F_e", "F_c", "F_f", "F_p", "F_v", "F_cot"):
            assert f[name] == getattr(nominal, name), name
        by_hand = (1.0 * f["F_l"] + 2.0 * f["F_b"] + 0.5 * f["F_e"] + 0.25 * f["F_c"] + 0.3 * f["F_v"] + 1.0 * f["F_cot"])
        assert f["F_t"] == pytest.approx(by_hand, abs=1e-12)
    assert combine_values([3.0, -1.0, 2.0, 0.0], "cvar", 0.5) == -0.5
    with pytest.raises(BipedError, match="unknown combination rule"):
        combine_values([1.0], "median", 0.5)


@pytest.mark.slow
@pytest.mark.parametrize(
    "table, fragment",
    [
        ("push_phases = [0.2]", "push_phases and push_impulses go together"),
        ("push_phases = [1.2]\npush_impulses = [2.0]", "fractions of a step in [0, 1)"),
        ("push_step = -1", "push_step must be an integer >= 0"),
        ("combine = 'median'", "combine must be one of mean, min, cvar"),
        ("cvar_alpha = 0.0", "cvar_alpha must be in (0, 1]"),
        ("start_speeds = [0.0]", "start_speeds must be > 0"),
        ("frictions = [-0.2]", "frictions must be > 0"),
        ("slopes = [45]", "within +-30 degrees"),
        ("push_horizon = 1e9", "push_horizon"),
        ("early_stop = 'yes'", "early_stop must be true or false"),
        ("combined = 'some'", "combined must be one of all, balance"),
        ("push_impulses = ['x']\npush_phases = [0.1]", "push_impulses must be a number"),
    ],
)
def test_bad_perturbation_settings_are_one_line_errors(tmp_path, table, fragment, capfd):
    cfg = tmp_path / "bad.toml"
    cfg.write_text(f"[perturbations]\n{table}\n")
    assert_one_line_error(run_main(capfd, "learn", "--config", cfg, "--out", tmp_path / "run"), fragment)
    assert not (tmp_path / "run").exists()


def test_learned_controller_constants_are_part_of_the_vector():
    sim = SimConfig(episode=EpisodeConfig(duration=2.0))
    objective = GaitObjective(sim=dataclasses.replace(sim, controller=dataclasses.replace(sim.controller,
                              balance_feedback="swing-hip")), variables=("balance_cd", "balance_cv"))  # fmt: skip
    vector = np.concatenate([load_gains("walker").to_vector(), [0.3, 0.1]])
    gains, controller = objective.configure(vector)
    assert (controller.balance_cd, controller.balance_cv) == (0.3, 0.1) and gains == load_gains("walker")
    assert objective(vector)["summary"] == simulate("walker", duration=2.0, controller=controller, record="fitness").summary
    with pytest.raises(BipedError, match="vector of 15 learned variables"):
        objective(load_gains("walker").to_vector())
    with pytest.raises(BipedError, match="not a learnable controller constant"):
        GaitObjective(variables=("kp1",))
