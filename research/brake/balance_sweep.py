"""robust-brake with its balance feedback's gains changed by a config, on the pushes it fails.

The pushes are +-4 and +-4.5 N s at phases 0.125-0.5 of the step after exchange 5 (16 walks of 20 s, every
other axis none); one JSON line per setting is printed and appended to research/brake/balance_sweep.jsonl
(docs/explanation/research/loading_brake.md section 7).  A setting is CD:CV (rad/m, rad/(m/s)); "own" stands
for robust-brake's learned value.

    python research/brake/balance_sweep.py own:-0.8 own:-0.6 0.6:own
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

from biped.control.gains import load_gain_set

BIPED = str(Path(sys.executable).with_name("biped"))
OUT = Path(__file__).with_name("balance_sweep.jsonl")
NONE_AXES = ("--slopes", "--mass-changes", "--torso-mass-changes", "--start-speeds", "--frictions",
             "--motor-strength-changes", "--floor-steps", "--rough-heights", "--commanded-speeds")  # fmt: skip
PUSHES = ("--push-impulses=-4.5,-4,4,4.5", "--push-phases", "0.125,0.25,0.375,0.5")


def measure(cd: float, cv: float) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        config = Path(tmp) / "c.toml"
        config.write_text(f"[controller]\nbalance_cd = {cd!r}\nbalance_cv = {cv!r}\n")
        done = subprocess.run([BIPED, "robustness", "--gains", "robust-brake", "--config", str(config), "--json",
                               *PUSHES, *[x for a in NONE_AXES for x in (a, "none")], "--workers", "1"],
                              capture_output=True, text=True)  # fmt: skip
    if not done.stdout.strip():
        raise SystemExit(f"cd {cd}, cv {cv}: exit {done.returncode}: {done.stderr.strip()[-500:]}")
    grid = json.loads(done.stdout)
    return {"cd": cd, "cv": cv, "nominal": grid["nominal"]["survived"],
            "per_phase": {k: [v["forward"], v["backward"]] for k, v in grid["largest_push_Ns"].items()},
            "survived": sum(bool(c["survived"]) for c in grid["cases"]), "of": len(grid["cases"])}  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("settings", nargs="+", metavar="CD:CV")
    args = parser.parse_args()
    own = load_gain_set("robust-brake").settings["controller"]
    with OUT.open("a") as out:
        for setting in args.settings:
            cd, cv = (own[key] if text == "own" else float(text)
                      for key, text in zip(("balance_cd", "balance_cv"), setting.split(":")))  # fmt: skip
            row = json.dumps(measure(cd, cv))
            print(row, flush=True)
            out.write(row + "\n")


if __name__ == "__main__":
    main()
