"""Learning through a real local Ray cluster gives the serial evaluator's result."""

import json

import pytest

from _cli import run_cli

ray = pytest.importorskip("ray", reason="Ray is not installed; pip install 'biped[ray]' to run these tests")
pytestmark = pytest.mark.ray

SHORT_TOML = "[episode]\nduration = 1.5\n"


def test_learn_through_ray_writes_the_serial_best_json(tmp_path):
    cfg = tmp_path / "short.toml"
    cfg.write_text(SHORT_TOML)
    common = ["learn", "--config", cfg, "--max-evals", "16", "--no-render", "--quiet"]
    serial = run_cli(*common, "--executor", "serial", "--out", tmp_path / "serial")
    assert serial.returncode == 0, serial.stderr
    on_ray = run_cli(*common, "--executor", "ray", "--workers", "2", "--out", tmp_path / "ray")
    assert on_ray.returncode == 0, on_ray.stderr
    a = json.loads((tmp_path / "serial" / "best.json").read_text())
    b = json.loads((tmp_path / "ray" / "best.json").read_text())
    assert a["gains"] == b["gains"] and a["fitness"] == b["fitness"] and a["evaluations"] == b["evaluations"]
