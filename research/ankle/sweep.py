"""A gain set with extra [controller] keys, without re-learning: the push grid alone and a 60 s walk per setting.

Each SETTING is ``off`` (the gain set as it is) or ``key=value[,key=value...]`` of ``[controller]`` keys (strings
unquoted: ``loading_ankle=stance-rate,loading_ankle_gain=5``).  For each it writes a config, runs ``biped robustness
--gains NAME --config C.toml --json`` with every axis but the pushes ``none`` (the default push grid: 28 impulses at 8
phases of the step from exchange 5) and ``biped walk --gains NAME --config C.toml --duration 60 --json``, and prints
one JSON line (as research/swing_timing/sweep.py): the largest push survived at every phase (forward / backward), per
phase, the pushes survived of the grid, and the 60 s walk's speed, CoT, torso pitch and joints out of range.

    python research/ankle/sweep.py robust-floor-start off loading_ankle=stance-rate,loading_ankle_gain=5
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

BIPED = str(Path(sys.executable).with_name("biped"))
NONE_AXES = ("--slopes", "--mass-changes", "--torso-mass-changes", "--start-speeds", "--frictions",
             "--motor-strength-changes", "--floor-steps", "--rough-heights", "--commanded-speeds")  # fmt: skip


def parse(setting: str) -> dict:
    if setting == "off":
        return {}
    out = {}
    for item in setting.split(","):
        key, value = item.split("=")
        try:
            out[key] = float(value)
        except ValueError:
            out[key] = value
    return out


def toml(keys: dict) -> str:
    lines = [f"{k} = {json.dumps(v)}" for k, v in keys.items()]
    return "[controller]\n" + "\n".join(lines) + "\n" if lines else ""


def run_json(args: list[str]) -> dict:
    done = subprocess.run([BIPED, *args], capture_output=True, text=True)
    if done.returncode != 0 and not done.stdout.strip():
        raise SystemExit(f"biped {' '.join(args)}: exit {done.returncode}: {done.stderr.strip()[-2000:]}")
    return json.loads(done.stdout)


def measure(name: str, keys: dict, walk: float) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        config = Path(tmp) / "c.toml"
        config.write_text(toml(keys))
        common = ["--gains", name, "--config", str(config), "--json"]
        grid = run_json(["robustness", *common, *[x for a in NONE_AXES for x in (a, "none")], "--workers", "1"])
        w = run_json(["walk", *common, "--duration", str(walk)])
    w = w.get("summary", w)
    pushes = [c for c in grid["cases"] if c.get("kind") == "push"]
    return {
        "gains": name, "controller": keys,
        "every_phase_Ns": grid["largest_push_Ns"]["overall"],
        "per_phase_Ns": {k: [v["forward"], v["backward"]] for k, v in grid["largest_push_Ns"].items() if k != "overall"},
        "pushes_survived": [sum(bool(c["survived"]) for c in pushes), len(pushes)],
        "nominal_survived": grid["nominal"]["survived"],
        "walk": {"duration_s": walk, "fell": w["fell"], "speed_mps": w["mean_speed_mps"], "cot": w["cost_of_transport"],
                 "pitch_rad": w["mean_abs_torso_pitch_rad"], "joints_out_of_range": w["joints_out_of_range"]},
    }  # fmt: skip


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("name", help="a shipped gain set or a gains JSON file")
    parser.add_argument("settings", nargs="+", help="off, or key=value[,key=value...] of [controller] keys")
    parser.add_argument("--walk", type=float, default=60.0, help="the walk's duration, s")
    args = parser.parse_args(argv)
    for setting in args.settings:
        print(json.dumps(measure(args.name, parse(setting), args.walk)), flush=True)


if __name__ == "__main__":
    main()
