"""Swing timing on a gain set without re-learning: the push grid alone and a 60 s walk per setting.

For each MODE:GAIN[:BELOW] (``[controller] swing_timing = MODE``, ``swing_timing_gain = GAIN``,
``swing_timing_gain_below = BELOW``, GAIN if not given: the linear law; ``off`` for the gain set as
it is) and, with a ``+po=GAIN`` suffix, ``[controller] push_off_timing = "stance-rate"``,
``push_off_timing_gain = GAIN``, ``push_off_timing_ref = --po-ref`` if given: ``off+po=1``,
``stance-rate:-3:0+po=1``) it writes a config, runs ``biped robustness --gains NAME --config C.toml
--json`` with every axis but the pushes ``none`` (the default push grid: 28 impulses at 8 phases of
the step from exchange 5) and ``biped walk --gains NAME --config C.toml --duration 60 --json``, and
prints one JSON line per setting: the largest push survived at every phase (forward / backward),
per phase, the pushes survived of the grid, and the 60 s walk's speed, CoT, torso pitch and joints
out of range.

    python research/swing_timing/sweep.py robust-floor-start off stance-rate:-3 stance-rate:-3:3 [--ref 1.2]
    python research/swing_timing/sweep.py robust-floor-start off+po=1 stance-rate:-3:0+po=1 [--po-ref 1.2]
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


def config_text(mode: str, gain: float, below: float, ref: float | None, po: float | None = None,
                po_ref: float | None = None) -> str:
    text = ""
    if mode != "off":
        text = f'swing_timing = "{mode}"\nswing_timing_gain = {gain!r}\nswing_timing_gain_below = {below!r}\n'
        text += f"swing_timing_ref = {ref!r}\n" if ref is not None else ""
    if po is not None:
        text += f'push_off_timing = "stance-rate"\npush_off_timing_gain = {po!r}\n'
        text += f"push_off_timing_ref = {po_ref!r}\n" if po_ref is not None else ""
    return "[controller]\n" + text if text else ""


def run_json(args: list[str]) -> dict:
    done = subprocess.run([BIPED, *args], capture_output=True, text=True)
    if done.returncode != 0 and not done.stdout.strip():
        raise SystemExit(f"biped {' '.join(args)}: exit {done.returncode}: {done.stderr.strip()[-2000:]}")
    return json.loads(done.stdout)


def measure(name: str, mode: str, gain: float, below: float, ref: float | None, walk: float,
            po: float | None = None, po_ref: float | None = None) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        config = Path(tmp) / "swing.toml"
        config.write_text(config_text(mode, gain, below, ref, po, po_ref))
        common = ["--gains", name, "--config", str(config), "--json"]
        grid = run_json(["robustness", *common, *[x for a in NONE_AXES for x in (a, "none")], "--workers", "1"])
        w = run_json(["walk", *common, "--duration", str(walk)])
    w = w.get("summary", w)
    pushes = [c for c in grid["cases"] if c.get("kind") == "push"]
    return {
        "gains": name, "swing_timing": mode, "gain": gain, "gain_below": below, "ref": ref,
        "push_off_timing_gain": po, "push_off_timing_ref": po_ref,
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
    parser.add_argument("settings", nargs="+", help="off, or MODE:GAIN[:BELOW] (stance-rate:-3, stance-rate:-3:3)")
    parser.add_argument("--ref", type=float, default=None, help="swing_timing_ref, rad/s (default: the setting's)")
    parser.add_argument("--po-ref", type=float, default=None, help="push_off_timing_ref, rad/s (default: the setting's)")
    parser.add_argument("--walk", type=float, default=60.0, help="the walk's duration, s")
    args = parser.parse_args(argv)
    for item in args.settings:
        item, _, po = item.partition("+po=")
        mode, *gains = item.split(":")
        gain = float(gains[0]) if gains else 0.0
        below = float(gains[1]) if len(gains) > 1 else gain
        po_gain = float(po) if po else None
        print(json.dumps(measure(args.name, mode, gain, below, args.ref, args.walk, po_gain, args.po_ref)), flush=True)


if __name__ == "__main__":
    main()
