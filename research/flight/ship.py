"""Writes biped/gains/robust-rough.json: `robust-brake`'s gains and settings with
research/brake/rb_clearance_pos45.toml's [controller] keys over them, key by key, as `biped walk --gains
robust-brake --config research/brake/rb_clearance_pos45.toml` walks them (docs/explanation/research/rough.md
section 14, docs/explanation/research/loading_brake.md section 6).

    python research/flight/ship.py
"""

from __future__ import annotations

import json
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
GAINS = ROOT / "biped" / "gains"
CONFIG = ROOT / "research" / "brake" / "rb_clearance_pos45.toml"


def robust_rough() -> dict:
    brake = json.loads((GAINS / "robust-brake.json").read_text())
    laws = tomllib.loads(CONFIG.read_text())["controller"]
    return {
        "gains": brake["gains"],
        "robot": brake["robot"],
        "controller": {**brake["controller"], **laws},
        "provenance": [
            "biped learn --experiment robust --out runs/robust makes the gains and every setting but the loading "
            "brake, the swing-foot clearance and the push-off step law (they are biped/gains/robust.json's); the "
            "brake is research/brake/brake.toml's [controller] table over them (biped/gains/robust-brake.json), and "
            "the clearance (push_off_end = toe-off, swing_foot_pitch) with the push-off step law at -45 N m/rad per s "
            "is research/brake/rb_clearance_pos45.toml's over that: biped walk --gains robust-brake --config "
            "research/brake/rb_clearance_pos45.toml walks this set (research/flight/ship.py writes this file).",
            "Not re-learned. Against robust-brake on the referee (2026-12-21, with the airborne test's allowance on "
            "uneven ground): MFPT on +-1 cm 549 steps (235-1692; 60 walks 383, 253-612) against 45.4, the sampled "
            "referee 100 and 106 of 200 against 92 and 111, 253 of 415 cases against 262, +2 / -3.5 N s at every "
            "phase against +3 / -3.5, 0.621 m/s at CoT 0.308 against 0.667 at 0.332; "
            "docs/explanation/research/rough.md section 14.",
        ],
    }


def main() -> None:
    (GAINS / "robust-rough.json").write_text(json.dumps(robust_rough(), indent=2) + "\n")


if __name__ == "__main__":
    main()
