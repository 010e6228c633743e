"""Regenerates tests/golden/summaries.json: the shipped gain sets' walks on the default robot.

    python tests/golden/regenerate.py                  # every shipped gain set
    python tests/golden/regenerate.py sturdy fast      # only these; every other entry kept as it is

Run it only when a change of the controller or the physics is meant to
change the walks (tests/test_golden.py then names every field that moved),
or with names for gain sets that were re-learned or added; commit the new
file with the reason in the message.
"""

from __future__ import annotations

import json
import platform
import sys
from pathlib import Path
from typing import Sequence

import mujoco
import numpy

from biped.control.gains import named_sets
from biped.sim.simulate import simulate

#: The episodes each shipped gain set walks: the paper's 5.5 s and a longer walk.
DURATIONS = (5.5, 20.0)
#: The summary entries that are pinned.
FIELDS = ("steps", "balance_time_s", "distance_m", "energy_J", "fell", "fall_reason")
PATH = Path(__file__).with_name("summaries.json")


def summaries(names: Sequence[str] | None = None) -> dict[str, dict[str, dict]]:
    """{gain set: {duration: {field: value}}} for ``names`` (default: every shipped gain set) and DURATIONS."""
    out = {}
    for name in named_sets() if names is None else names:
        out[name] = {}
        for duration in DURATIONS:
            summary = simulate(name, duration=duration).summary
            out[name][f"{duration:g}"] = {field: summary[field] for field in FIELDS}
    return out


def updated(old: dict[str, dict[str, dict]], names: Sequence[str]) -> dict[str, dict[str, dict]]:
    """``old`` with the entries of ``names`` walked again, the others as they are, in shipped-set order.

    Raises:
      SystemExit: (exit code 2, one line) for a name that is not a shipped gain set.
    """
    shipped = named_sets()
    unknown = [name for name in names if name not in shipped]
    if unknown:
        print(f"regenerate.py: {unknown[0]!r} is not a shipped gain set; choose from {', '.join(shipped)}", file=sys.stderr)
        raise SystemExit(2)
    new = {**old, **summaries(names)}
    return {name: new[name] for name in shipped if name in new}


def main(argv: Sequence[str] | None = None) -> None:
    names = list(sys.argv[1:] if argv is None else argv)
    if names:
        entries = updated(json.loads(PATH.read_text())["summaries"], names)
    else:
        entries = summaries()
    document = {
        "about": "biped walk --gains NAME --duration D on the default robot; see tests/golden/regenerate.py",
        "made_with": {"mujoco": mujoco.__version__, "numpy": numpy.__version__, "machine": platform.machine()},
        "summaries": entries,
    }
    PATH.write_text(json.dumps(document, indent=2) + "\n")  # repr of floats: every bit kept
    print(f"wrote {PATH}" + (f" ({', '.join(names)}; every other entry kept)" if names else ""))


if __name__ == "__main__":
    main()
