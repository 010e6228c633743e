"""The research's named gaits (robust, sturdy, efficient, fast): they carry the robot and
controller settings they were learned with, walk a minute as their provenance says, and a
config's keys go over those settings one by one."""

import json
from pathlib import Path

import pytest

from _cli import run_main
from biped.control.gains import load_gain_set, named_sets
from biped.experiments.config import ExperimentConfig
from biped.sim.simulate import simulate

CARRY_SETTINGS = ("robust", "sturdy", "efficient", "fast", "sturdy-v1", "efficient-v1", "fast-v1")
GAINS = Path(__file__).parents[1] / "biped" / "gains"


@pytest.mark.parametrize("name", CARRY_SETTINGS)
def test_the_named_gaits_carry_the_geared_robot_and_the_feedback(name):
    assert name in named_sets()
    settings = load_gain_set(name).settings
    assert settings["robot"] == {"hip_damping": 0.3, "knee_damping": 0.3, "ankle_damping": 0.3}
    assert settings["controller"]["balance_feedback"] == "swing-hip"


@pytest.mark.slow
def test_robust_walks_a_minute_efficiently_at_its_target_speed():
    summary = simulate("robust", duration=60.0).summary
    assert not summary["fell"] and summary["balance_time_s"] == 60.0
    assert 0.6 < summary["mean_speed_mps"] < 0.7  # trained for 0.70 m/s on its 12 s walk; measured 0.668 over 60 s
    assert summary["cost_of_transport"] < 0.35  # issue 9's target; measured 0.328 (robust-v1 0.325)
    assert summary["foot_flat_fraction"] > 0.5 and summary["joints_out_of_range"] == []
    audit = summary["energy_audit"]
    assert audit["damping_J"] < 0.6 * audit["motor_positive_J"]  # 2 N m s/rad would take ~85 %


def test_without_its_settings_the_same_gains_walk_another_robot():
    with_settings = simulate("robust", duration=5.5).summary
    gains = load_gain_set("robust").gains
    assert simulate(gains, duration=5.5).summary == with_settings  # the gains carry their settings
    bare = simulate(gains.replace(settings={}), duration=5.5).summary  # the default robot: 2 N m s/rad, no feedback
    assert bare != with_settings


@pytest.mark.slow
def test_a_config_goes_over_the_gain_sets_settings_key_by_key(tmp_path, capfd):
    config = tmp_path / "slow_start.toml"
    config.write_text("[initial]\nspeed = 0.5  # m/s\n\n[robot]\nknee_damping = 0.4\n")
    merged = ExperimentConfig.load(config, base=load_gain_set("robust").settings).sim
    assert merged.initial.speed == 0.5
    assert merged.robot.knee_damping == 0.4 and merged.robot.hip_damping == 0.3  # the gain set's, kept
    assert merged.controller.balance_feedback == "swing-hip"

    proc = run_main(capfd, "walk", "--gains", "robust", "--config", config, "--duration", "3", "--json")
    assert proc.returncode == 0, proc.stderr
    walked = json.loads(proc.stdout)
    by_hand = simulate(load_gain_set("robust").gains, duration=3.0, spec=merged.robot, controller=merged.controller,
                       initial=merged.initial).summary
    assert walked["distance_m"] == pytest.approx(by_hand["distance_m"], rel=1e-12)
    assert walked["steps"] == by_hand["steps"]
    default_start = json.loads(run_main(capfd, "walk", "--gains", "robust", "--duration", "3", "--json").stdout)
    assert walked["distance_m"] != pytest.approx(default_start["distance_m"], rel=1e-6)


LEARNED = {"robust": "robust-floor-start", "robust-v1": "sturdy-v1", "upright-a": "upright-start", "upright": "upright-a",
           "upright-c": "upright", "upright-d": "upright-c", "upright-e": "upright-e-start", "upright-f": "upright-e",
           "robust-floor": "robust-v1", "robust-start": "robust-v1",
           "robust-floor-start": "robust-floor", "robust-hold": "robust-floor-start", "robust-eco": "robust",
           "sturdy": "sturdy-v1",
           "efficient": "efficient-v1", "fast": "fast-v1"}


@pytest.mark.parametrize("name", LEARNED)
def test_the_gait_is_what_its_experiment_learned(name):
    """biped/gains/NAME.json is the result of `biped learn --experiment NAME`: the experiment's own objective,
    given the shipped gains and feedback gains, scores what the run recorded."""
    from biped.evaluate.objective import GaitObjective
    from biped.experiments.registry import experiment

    shipped = json.loads((GAINS / f"{name}.json").read_text())
    config = experiment(name).config()
    learn = config.learn_config(source=f"{name}.toml")
    assert shipped["learned"]["experiment"] == name and shipped["learned"]["start"] == learn.start == LEARNED[name]
    assert shipped["learned"]["evaluations"] == learn.max_evals
    objective = GaitObjective(sim=config.sim, fitness=config.fitness, weights=learn.weights, variables=learn.variables)
    gain_set = load_gain_set(name)
    assert gain_set.settings["robot"] == {k: getattr(config.sim.robot, k) for k in gain_set.settings["robot"]}
    vector = list(gain_set.gains.to_vector()) + [shipped["controller"][name] for name in learn.variables]
    record = objective(vector)
    for criterion, value in shipped["learned"]["fitness"].items():
        assert record["fitness"][criterion] == pytest.approx(value, rel=1e-9, abs=1e-12), criterion


@pytest.mark.parametrize("name", ["sturdy", "efficient", "fast"])
def test_the_research_sets_before_their_relearning_are_kept_as_v1(name):
    """NAME-v1 is the research's set (its search record and the removed script's commands) and says
    that its chain cannot be replayed on the product."""
    old = json.loads((GAINS / f"{name}-v1.json").read_text())
    assert old["search"]["timestep_s"] == 0.001 and old["search"]["rule"] == "mean"
    assert any("cannot be replayed" in line for line in old["provenance"])
    assert any(line.startswith("nice -n 15 python benchmarks/robust_search.py search") for line in old["provenance"])
    assert load_gain_set(f"{name}-v1").settings["controller"]["balance_cd"] == old["controller"]["balance_cd"]


@pytest.mark.parametrize("name", named_sets())
def test_every_shipped_gain_set_says_where_it_came_from(name):
    """Its provenance names the biped command that makes it, or says truthfully that none does."""
    data = json.loads((GAINS / f"{name}.json").read_text())
    provenance = data["provenance"]
    assert isinstance(provenance, list) and provenance and all(isinstance(line, str) and line for line in provenance)
    text = " ".join(provenance)
    assert "biped learn" in text or "no command makes" in text or "cannot be replayed" in text, text
    if "learned" in data:  # made by a product experiment: its provenance starts with that command
        assert provenance[0].startswith(f"biped learn --experiment {data['learned']['experiment']} ")


def test_the_reshipped_robust_is_robust_holds_run_and_robust_v1_keeps_issue_9s():
    """Issue 17 re-shipped `robust` as robust-hold's gains: the same gains and settings, made by an experiment
    whose every table is robust-hold's; robust-v1 is the `robust` of issue 9, its experiment from sturdy-v1."""
    from biped.experiments.registry import experiment

    robust, hold, v1 = (load_gain_set(name) for name in ("robust", "robust-hold", "robust-v1"))
    assert robust.gains == hold.gains and robust.settings == hold.settings
    assert robust.gains != v1.gains and v1.settings["controller"].get("knee_hold") is None
    new, same = experiment("robust").config(), experiment("robust-hold").config()
    assert (new.sim, new.fitness, new.learn) == (same.sim, same.fitness, same.learn)
    assert experiment("robust-v1").config().learn_config(source="robust-v1.toml").start == "sturdy-v1"
