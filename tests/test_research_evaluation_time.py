"""research/evaluation_time.py: one evaluation of a shipped experiment's objective, timed, and the
research scripts' use of the public API only."""

import ast
import json
import subprocess
import sys
from pathlib import Path

import pytest

from _cli import assert_one_line_error

RESEARCH = Path(__file__).parents[1] / "research"
sys.path.insert(0, str(RESEARCH))
import evaluation_time  # noqa: E402  (research/evaluation_time.py)


def test_the_robust_v1_experiment_scores_the_shipped_robust_v1_as_its_run_recorded():
    """At the experiment's own step the timed evaluation is the objective biped learn ran: for the shipped
    `robust-v1` it gives the fitness the run recorded in biped/gains/robust-v1.json."""
    shipped = json.loads((Path(__file__).parents[1] / "biped" / "gains" / "robust-v1.json").read_text())
    result = evaluation_time.evaluation_time("robust-v1", gains="robust-v1", timesteps=[0.001])
    row = result["timesteps"]["0.001"]
    assert result["gains"] == "robust-v1" and row["episodes"] == 20 and not row["nominal_fell"]
    assert row["simulated_s"] == 12.0 + 7 * 6.0 + 12 * 4.0  # nominal, 7 from the start, 12 pushes at step phases
    for name, value in shipped["learned"]["fitness"].items():
        assert row["fitness"][name] == pytest.approx(value, rel=1e-9, abs=1e-12), name
    assert row["wall_s"] > 0 and 0 < row["cpu_s"] < 10 * row["wall_s"]


def test_a_coarser_step_is_another_evaluation():
    rows = evaluation_time.evaluation_time("efficient", timesteps=[0.001, 0.0015])["timesteps"]
    assert list(rows) == ["0.001", "0.0015"] and rows["0.001"]["episodes"] == rows["0.0015"]["episodes"] == 7
    assert rows["0.001"]["fitness"]["F_t"] != rows["0.0015"]["fitness"]["F_t"]


@pytest.mark.slow
@pytest.mark.parametrize(
    "args, fragment",
    [
        (["moonwalk"], "unknown experiment 'moonwalk'"),
        (["robust-v1", "--timesteps", "0.001,fast"], "got 'fast'"),
        (["robust-v1", "--timesteps", "2"], "seconds in (0, 1)"),
        (["robust-v1", "--repeat", "0"], "--repeat must be an integer >= 1"),
        (["robust-v1", "--gains", "nowhere.json"], "no gains named 'nowhere.json'"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(args, fragment):
    proc = subprocess.run([sys.executable, str(RESEARCH / "evaluation_time.py"), *args], capture_output=True, text=True,
                          timeout=300)  # fmt: skip
    assert_one_line_error(proc, fragment)


@pytest.mark.parametrize("script", sorted(RESEARCH.glob("*.py")), ids=lambda p: p.name)
def test_research_scripts_use_only_public_names(script):
    """No private module or name of biped (nothing that starts with an underscore)."""
    for node in ast.walk(ast.parse(script.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.split(".")[0] == "biped":
            assert not any(part.startswith("_") for part in node.module.split(".")), node.module
            assert not any(alias.name.startswith("_") for alias in node.names), [a.name for a in node.names]
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.split(".")[0] == "biped":
                    assert not any(part.startswith("_") for part in alias.name.split(".")), alias.name
