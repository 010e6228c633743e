"""Tests of the shipped experiments' registry (biped/experiments/registry.py), over everything registered."""

from __future__ import annotations

from pathlib import Path

import pytest

from biped.errors import BipedError
from biped.experiments.config import ExperimentConfig, LearnConfig
from biped.experiments.registry import EXPERIMENTS, Experiment, experiment
from biped.optimize.methods import METHODS, params


@pytest.mark.parametrize("name", list(EXPERIMENTS))
def test_every_experiments_config_loads_and_its_learn_table_makes_a_run(name):
    """dm_control style: each registered experiment is a valid config, down to its optimizer's params."""
    shipped = experiment(name)
    assert shipped.name == name and shipped.summary and "\n" not in shipped.summary
    path = shipped.path()
    assert path is None or Path(path).is_file()
    config = shipped.config()
    assert isinstance(config, ExperimentConfig)
    learn = config.learn_config(source=f"experiment {name}")
    assert isinstance(learn, LearnConfig) and learn.optimizer in METHODS
    params(METHODS[learn.optimizer], learn.optimizer_options())  # every option known, every value accepted


def test_paper_is_the_defaults():
    config = experiment("paper").config()
    assert config == ExperimentConfig.load(None)
    assert config.learn_config(source="paper") == LearnConfig()


def test_an_unknown_experiment_names_every_registered_one():
    with pytest.raises(BipedError) as raised:
        experiment("moonwalk")
    message = str(raised.value)
    assert "unknown experiment 'moonwalk'" in message and all(name in message for name in EXPERIMENTS)


def test_learn_help_lists_every_registered_experiment_with_its_summary(capsys, monkeypatch):
    from biped.cli import main

    monkeypatch.setitem(EXPERIMENTS, "tiny", Experiment("tiny", "a registered experiment for this test"))
    with pytest.raises(SystemExit):
        main(["learn", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert ", ".join(EXPERIMENTS) in text
    for shipped in EXPERIMENTS.values():
        assert f"{shipped.name} {' '.join(shipped.summary.split())}" in text
