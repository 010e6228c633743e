"""examples/: the PPO example runs end to end (a few steps) where Stable-Baselines3 is installed."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("gymnasium")
pytest.importorskip("stable_baselines3", reason="the rl extra is not installed (pip install -e '.[gym,rl]')")

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "ppo_residual.py"


@pytest.mark.slow
def test_ppo_residual_writes_its_learning_curve(tmp_path):
    out = tmp_path / "ppo.json"
    argv = ["--timesteps", "128", "--n-steps", "64", "--eval-every", "64", "--eval-episodes", "1", "--duration", "0.06"]
    run = subprocess.run([sys.executable, str(EXAMPLE), *argv, "--json-out", str(out)], capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr[-2000:]
    record = json.loads(out.read_text())
    assert record["command"] == "python examples/ppo_residual.py " + " ".join(argv)
    result = record["result"]
    assert json.loads(run.stdout) == result
    assert [row["timesteps"] for row in result["ppo"]] == [0, 64, 128]
    alone = result["controller_alone"]
    assert alone["episodes"] == 1 and alone["time_s"] == pytest.approx(0.06) and alone["falls"] == 0
    assert all(row["time_s"] == pytest.approx(0.06) for row in result["ppo"])
