"""Regenerates tests/golden/summaries.json: the shipped gain sets' walks on the default robot.

    python tests/golden/regenerate.py

Run it only when a change of the controller or the physics is meant to
change the walks (tests/test_golden.py then names every field that moved);
commit the new file with the reason in the message.
"""

from __future__ import annotations

import json
import platform
from pathlib import Path

import mujoco
import numpy

from biped.control.gains import named_sets
from biped.sim.simulate import simulate

#: The episodes each shipped gain set walks: the paper's 5.5 s and a longer walk.
DURATIONS = (5.5, 20.0)
#: The summary entries that are pinned.
FIELDS = ("steps", "balance_time_s", "distance_m", "energy_J", "fell", "fall_reason")
PATH = Path(__file__).with_name("summaries.json")


def summaries() -> dict[str, dict[str, dict]]:
    """{gain set: {duration: {field: value}}} for every shipped gain set and DURATIONS."""
    out = {}
    for name in named_sets():
        out[name] = {}
        for duration in DURATIONS:
            summary = simulate(name, duration=duration).summary
            out[name][f"{duration:g}"] = {field: summary[field] for field in FIELDS}
    return out


def main() -> None:
    document = {
        "about": "biped walk --gains NAME --duration D on the default robot; see tests/golden/regenerate.py",
        "made_with": {"mujoco": mujoco.__version__, "numpy": numpy.__version__, "machine": platform.machine()},
        "summaries": summaries(),
    }
    PATH.write_text(json.dumps(document, indent=2) + "\n")  # repr of floats: every bit kept
    print(f"wrote {PATH}")


if __name__ == "__main__":
    main()
