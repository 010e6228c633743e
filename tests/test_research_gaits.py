"""research/gaits.py: the referee document from the product's own commands, and the verdict comparison."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from _cli import assert_one_line_error, run_cli, run_main

RESEARCH = Path(__file__).parents[1] / "research"
sys.path.insert(0, str(RESEARCH))
import gaits  # noqa: E402  (research/gaits.py)


def _tiny_grid() -> list[str]:
    """A tiny grid: one phase of step 1, a push too small and one too large to survive, one slope; 3 s walks.
    (The flags as this tree's ``biped robustness --help`` names them: the axis registry renamed some.)"""
    names = run_cli("robustness", "--help").stdout
    if "--push-impulses" in names:
        axes = ["--push-phases=0", "--push-impulses=-20,0.5", "--mass-changes=none", "--torso-mass-changes=none"]
        axes += ["--motor-strength-changes=none"] if "--motor-strength-changes" in names else []
        axes += ["--floor-steps=none", "--rough-heights=none"] if "--floor-steps" in names else []
    else:
        axes = ["--phases=0", "--impulses=-20,0.5", "--masses=none"]
    return ["--duration", "3", "--push-step", "1", "--slopes=1", "--start-speeds=none", "--frictions=none", *axes,
            "--workers", "1"]  # fmt: skip


TINY = _tiny_grid()


def _report(*cases):
    return {"cases": [dict(kind=k, value=v, phase=p, survived=s) for k, v, p, s in cases]}


def test_compare_counts_the_verdicts_that_differ(tmp_path):
    a = _report(("push", 2.5, 0.125, True), ("push", -3.0, 0.0, False), ("slope", -3.0, None, False), ("friction", 0.25, None, True))
    b = _report(("push", 2.5, 0.125, False), ("push", -3.0, 0.0, False), ("slope", -3.0, None, True), ("friction", 0.25, None, True))
    (tmp_path / "a.json").write_text(json.dumps(a))
    (tmp_path / "b.json").write_text(json.dumps(b))
    result = gaits.compare(str(tmp_path / "a.json"), str(tmp_path / "b.json"))
    # by hand: a fails push -3 @0 and slope -3; b fails push +2.5 @0.125 and push -3 @0
    assert result["cases"] == [4, 4] and result["failed"] == [2, 2]
    assert result["differ"] == 2 and result["differ_pushes"] == 1
    assert result["only_a_failed"] == ["slope -3"] and result["only_b_failed"] == ["push +2.5 @0.125"]
    assert gaits.compare(str(tmp_path / "a.json"), str(tmp_path / "a.json"))["differ"] == 0


@pytest.mark.slow
def test_referee_runs_the_products_commands_and_compare_reads_its_document(tmp_path, capfd):
    out = tmp_path / "gaits.json"
    proc = subprocess.run([sys.executable, str(RESEARCH / "gaits.py"), "referee", "walker", "--walk", "2", "--analyze",
                           "--out", str(out), "--", *TINY], capture_output=True, text=True, timeout=300)  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    record = json.loads(out.read_text())
    assert record["command"] == "python research/gaits.py referee walker --walk 2 --analyze -- " + " ".join(TINY)
    assert {"measured", "cpus", "load_average"} <= set(record)
    entry = record["result"]["walker"]
    assert entry["commands"][0].startswith("biped robustness --gains walker --json --duration 3")
    assert entry["commands"][1:] == ["biped walk --gains walker --duration 2 --json", "biped analyze --gains walker --json"]
    cycle = json.loads(run_main(capfd, "analyze", "--gains", "walker", "--json").stdout)
    assert entry["cycle"]["max_floquet"] == cycle["max_floquet"] and entry["cycle"]["converged"] == cycle["converged"]

    direct = json.loads(run_cli("robustness", "--gains", "walker", "--json", *TINY).stdout)
    referee = entry["robustness"]
    assert referee["failed"] == gaits.failed_cases(direct) and referee["cases"] == len(direct["cases"]) == 4
    assert "push -20 @0" in referee["failed"] and "push +0.5 @0" not in referee["failed"]
    assert referee["survived"] + len(referee["failed"]) == referee["cases"]
    assert referee["largest_push_Ns"] == direct["largest_push_Ns"] and referee["ranges"] == direct["ranges"]

    walk = json.loads(run_main(capfd, "walk", "--gains", "walker", "--duration", "2", "--json").stdout)
    assert entry["walk"] == {"duration_s": 2.0, **{field: walk[field] for field in gaits.WALK_FIELDS}}

    (tmp_path / "direct.json").write_text(json.dumps(direct))
    assert gaits.compare(f"{out}:walker", str(tmp_path / "direct.json"))["differ"] == 0

    row = gaits.table(str(out)).splitlines()[2]
    assert row.startswith("| `walker` | walks 2 s | ") and f"{walk['mean_speed_mps']:.3f}" in row
    overall = direct["largest_push_Ns"]["overall"]  # the referee's smallest over the phases
    assert row.split(" | ")[4] == f"+{overall['forward']:g} / {overall['backward']:g}"


def test_table_renders_every_column_from_the_document(tmp_path):
    entry = {
        "walk": {"duration_s": 60.0, "fell": False, "balance_time_s": 60.0, "mean_speed_mps": 0.6512, "cost_of_transport": 0.3094,
                 "foot_flat_fraction": 0.664, "joints_out_of_range": []},
        "robustness": {"largest_push_Ns": {"overall": {"forward": 2.5, "backward": -2.0}},
                       "ranges": {"slope": [-3.0, 4.0], "start_speed": [0.4, 0.8], "mass_all": [-20.0, 20.0], "friction": None}},
        "cycle": {"max_floquet": 0.6612},
    }  # fmt: skip
    path = tmp_path / "doc.json"
    path.write_text(json.dumps({"result": {"robust": entry}}))
    lines = gaits.table(str(path)).splitlines()
    assert len(lines) == 3 and lines[1].count("---|") == 12
    assert lines[2] == ("| `robust` | walks 60 s | 0.651 | 0.309 | +2.5 / -2 | -3 .. 4 | 0.4 .. 0.8 | -20 .. 20 | falls | 66 % "
                        "| none | 0.66 |")  # fmt: skip


@pytest.mark.slow
@pytest.mark.parametrize(
    "args, fragment",
    [
        (["referee", "no-such-gait", "--walk", "1"], "biped robustness --gains no-such-gait --json failed (exit 2)"),
        (["referee", "walker", "walker"], "named twice"),
        (["referee", "walker", "--walk", "0"], "--walk must be > 0 s"),
        (["compare", "missing.json", "other.json"], "no report missing.json"),
        (["table", "missing.json"], "no referee document missing.json"),
        (["compare", "a.json", "b.json", "--", "--workers", "1"], "compare takes no flags after --"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(tmp_path, args, fragment):
    proc = subprocess.run([sys.executable, str(RESEARCH / "gaits.py"), *args], capture_output=True, text=True,
                          cwd=tmp_path, timeout=300)  # fmt: skip
    assert_one_line_error(proc, fragment)


def test_compare_names_a_missing_gait_of_a_referee_document(tmp_path):
    path = tmp_path / "doc.json"
    path.write_text(json.dumps({"result": {"sturdy": {"robustness": {"failed": [], "cases": 1}}}}))
    with pytest.raises(gaits.ResearchError, match="has no gait 'fast'; it has: sturdy"):
        gaits.compare(f"{path}:sturdy", f"{path}:fast")
    path.write_text(json.dumps({"nominal": {}}))
    with pytest.raises(gaits.ResearchError, match="not a biped robustness report"):
        gaits.load_verdicts(str(path))


def test_plot_draws_every_gait_at_its_speed_and_cost_with_its_push_label(tmp_path):
    def entry(speed, cot, forward, backward, fell=False):
        return {"walk": {"duration_s": 60.0, "fell": fell, "mean_speed_mps": speed, "cost_of_transport": cot},
                "robustness": {"largest_push_Ns": {"overall": {"forward": forward, "backward": backward}}}}  # fmt: skip

    path = tmp_path / "doc.json"
    path.write_text(json.dumps({"result": {"robust": entry(0.651, 0.309, 2.5, -2.0), "slow": entry(0.3, 0.5, 1.0, -3.0, True)}}))
    out = tmp_path / "plots" / "tradeoff.png"
    points = gaits.plot(str(path), str(out))
    assert [(p["name"], p["speed_mps"], p["cost_of_transport"], p["label"], p["fell"]) for p in points] == [
        ("robust", 0.651, 0.309, "+2.5/-2 N s", False), ("slow", 0.3, 0.5, "+1/-3 N s", True)]  # fmt: skip
    assert [p["size_Ns"] for p in points] == [2.0, 1.0]  # the smaller of the two directions
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with pytest.raises(gaits.ResearchError, match="name it OUT.png, got x.svg"):
        gaits.plot(str(path), "x.svg")
    with pytest.raises(gaits.ResearchError, match="no referee document"):
        gaits.plot(str(tmp_path / "missing.json"), str(out))
