"""biped.experiments.config: the [learn] table's checks and defaults, the TOML the run folders are written
with, and the optional tables a config file may hold."""

from __future__ import annotations

import dataclasses
import tomllib

import pytest

from biped.errors import BipedError
from biped.experiments.config import ExperimentConfig, LearnConfig, to_toml


def test_to_toml_writes_every_kind_of_value_and_reads_back_less_the_nones():
    tables = {"learn": {"start": "p0", "max_evals": 3, "scale": 0.5, "flag": True, "off": False, "weights": [3, 2.5],
                        "opt": {"a": 1, "b": None}, "none": None}, "robot": {}}  # fmt: skip
    text = to_toml(tables, header="h1\nh2")
    assert text == ('# h1\n# h2\n\n[learn]\nstart = "p0"\nmax_evals = 3\nscale = 0.5\nflag = true\noff = false\n'
                    'weights = [3, 2.5]\nopt = {a = 1}\n\n[robot]\n')  # fmt: skip
    back = tomllib.loads(text)
    assert back["learn"] == {"start": "p0", "max_evals": 3, "scale": 0.5, "flag": True, "off": False,
                             "weights": [3, 2.5], "opt": {"a": 1}} and back["robot"] == {}  # fmt: skip


def test_the_optimizers_learning_options_are_the_documented_ones():
    """Powell's line search closes at a bracket of ~6 % of the value (xtol 0.05) and stops below a 0.1 %
    decrease of F_t per iteration; the random search spreads one unit."""
    powell = LearnConfig().optimizer_options()
    assert (powell["xtol"], powell["ftol"]) == (0.05, 1e-3)
    assert LearnConfig(optimizer="random").optimizer_options() == {"spread": 1.0}


def test_learn_config_is_checked_once_and_cannot_be_changed_after():
    c = LearnConfig()
    with pytest.raises(dataclasses.FrozenInstanceError):
        c.max_evals = 0


@pytest.mark.parametrize("keys, message", [
    ({"optimizer": "nope"}, r"unknown optimizer 'nope'; choose one of .*powell"),
    ({"optimizer": {"name": "powell"}}, r"unknown optimizer \{'name': 'powell'\}; choose one of"),
    ({"scale": 10.5}, r"learn.scale must be at most 10, got 10.5; at 10 Powell's first step"),
    ({"variables": "balance_cd"}, r"learn.variables must be a list of controller constants, got 'balance_cd'"),
    ({"variables": {"balance_cd": 1}}, r"learn.variables must be a list of controller constants, got \{'balance_cd': 1\}"),
    ({"variables": ["kp1"]}, r"learn.variables: 'kp1' is not a learnable controller constant; choose from balance_cd"),
    ({"variables": [3]}, r"learn.variables: 3 is not a learnable controller constant"),
    ({"workers": 0}, r"learn.workers must be an integer >= 1, got 0"),
])  # fmt: skip
def test_bad_learn_values_are_refused_with_their_message(keys, message):
    with pytest.raises(BipedError, match=message):
        LearnConfig(**keys)


def test_the_largest_scale_and_a_single_worker_are_taken():
    assert LearnConfig(scale=10.0).scale == 10.0
    assert LearnConfig(workers=1).workers == 1


def test_a_config_files_sampling_and_metastability_tables_are_built(tmp_path):
    path = tmp_path / "c.toml"
    path.write_text("[sampling]\nsamples = 5\nseed = 3\n")
    config = ExperimentConfig.load(path)
    assert (config.sampling.samples, config.sampling.seed) == (5, 3) and config.metastability is None
    path.write_text("[metastability]\nseeds = 4\n")
    assert ExperimentConfig.load(path).metastability.seeds == 4
    assert ExperimentConfig.load(None).sampling is None


def test_local_workers_are_bounded_by_the_machine_and_a_ray_clusters_are_not():
    for executor in ("process", "ray"):  # ray without an address: a local instance
        with pytest.raises(BipedError, match=rf"workers for the {executor} evaluator must be at most"):
            LearnConfig(executor=executor, workers=10**6)
    assert LearnConfig(executor="ray", address="127.0.0.1:6379", workers=10**6).workers == 10**6


def test_result_dict_holds_what_decides_the_result_as_plain_lists():
    d = LearnConfig(variables=("balance_cd",), executor="serial", workers=1).result_dict()
    assert not {"executor", "workers", "address"} & set(d)
    assert d["variables"] == ["balance_cd"] and d["order"][-1] == "balance_cd" and d["weights"] == [3.0, 2.0, 1.0, 1.0]
    assert d["optimizer"] == "powell" and d["max_evals"] == 400


def test_a_loaded_config_names_its_file_and_a_gain_files_bad_setting_names_the_gain_file(tmp_path):
    path = tmp_path / "c.toml"
    path.write_text("[robot]\nfoot_mass = 0.2\n")
    assert ExperimentConfig.load(path).source == str(path)
    bad_base = {"robot": {"hip_damping": "x"}}
    with pytest.raises(BipedError, match=r"hip_damping must be a number.*\(in the 'robot' entry of g.json\)"):
        ExperimentConfig.load(path, base=bad_base, base_source="g.json")
    with pytest.raises(BipedError, match=r"hip_damping must be a number.*\(in \[robot\] of .*c.toml\)"):
        ExperimentConfig.load(path, base=bad_base)  # no gain file to name: the config's tables are blamed


def test_learn_config_drops_the_callers_keys_and_takes_the_flags_given():
    config = ExperimentConfig(learn={"max_evals": 5, "seed": 2, "optimizer": "cma"})
    learn = config.learn_config(source="x", drop=("seed",), optimizer="random", scale=None)
    assert (learn.max_evals, learn.seed, learn.optimizer, learn.scale) == (5, 0, "random", 0.25)


def test_an_array_for_the_executor_is_one_line():
    # "truth value of an array ... is ambiguous" (hostile api3, s14)
    import numpy as np

    with pytest.raises(BipedError, match="learn.executor must be a text such as 'process'"):
        LearnConfig(executor=np.zeros((2, 3)))


@pytest.mark.parametrize("budget", [1_000_001, 99999999999999999999])
def test_a_budget_past_a_million_evaluations_is_one_line(budget):
    # learned until converged, then compare's curves asked for an array of 1e20 points (hostile rare, s14)
    from biped.experiments.config import MAX_EVALS

    assert LearnConfig(max_evals=MAX_EVALS).max_evals == 1_000_000
    with pytest.raises(BipedError, match="learn.max_evals must be at most 1,000,000 evaluations"):
        LearnConfig(max_evals=budget)
