"""Writes biped/gains/robust-brake.json: `robust`'s gains and settings with research/brake/brake.toml's
[controller] keys over them, key by key, as `biped walk --gains robust --config research/brake/brake.toml`
walks them (docs/explanation/research/loading_brake.md).

    python research/brake/ship.py
"""

from __future__ import annotations

import json
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
GAINS = ROOT / "biped" / "gains"
CONFIG = ROOT / "research" / "brake" / "brake.toml"


def robust_brake() -> dict:
    robust = json.loads((GAINS / "robust.json").read_text())
    brake = tomllib.loads(CONFIG.read_text())["controller"]
    return {
        "gains": robust["gains"],
        "robot": robust["robot"],
        "controller": {**robust["controller"], **brake},
        "provenance": [
            "biped learn --experiment robust --out runs/robust makes the gains and every setting but the loading "
            "brake (they are biped/gains/robust.json's); the loading brake is research/brake/brake.toml's "
            "[controller] table over them: biped walk --gains robust --config research/brake/brake.toml walks "
            "this set, and with --out DIR writes it as DIR/inputs.json (research/brake/ship.py writes this file).",
            "Not re-learned: re-learning robust with the brake on (research/brake/robust-brake-a.toml, -b.toml, 240 "
            "evaluations each) survived fewer referee cases (252 of 415) than the brake on robust's gains as they "
            "are (257); docs/explanation/research/loading_brake.md.",
        ],
    }


def main() -> None:
    (GAINS / "robust-brake.json").write_text(json.dumps(robust_brake(), indent=2) + "\n")


if __name__ == "__main__":
    main()
