"""Every shipped gain set's walk, as ``biped walk --gains NAME --duration D --json`` gives it.

For each named gain set (:func:`biped.named_sets`) and each duration (the paper's
5.5 s and a 60 s walk), runs the command line itself, so a gain set's robot and
controller settings apply exactly as they do for a user, and prints JSON:
``{"durations_s": [...], "sets": {NAME: {"5.5": summary, "60": summary}}}`` with
each walk's summary (steps, distance, fall, speed, cost of transport, foot-flat
fraction, energy audit ...).  The documentation's gain-set and energy tables are
rendered from it (``--json-out docs/results/gait_walks.json``).

Usage: python benchmarks/gait_walks.py [--durations 5.5,60] [--sets p0,walker,...]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys

from biped.control.gains import named_sets

from _results import add_json_out, emit  # benchmarks/_results.py: --json-out for the docs


def walk(name: str, duration: float) -> dict:
    """The summary ``biped walk --gains NAME --duration D --json`` prints."""
    out = subprocess.run(
        [sys.executable, "-m", "biped", "walk", "--gains", name, "--duration", f"{duration:g}", "--json"],
        capture_output=True, text=True, check=True, timeout=600,
    )
    return json.loads(out.stdout)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--durations", default="5.5,60", help="comma-separated walk durations (s)")
    parser.add_argument("--sets", default=None, help="comma-separated gain sets (default: every shipped set)")
    add_json_out(parser)
    args = parser.parse_args()
    durations = [float(d) for d in args.durations.split(",")]
    names = args.sets.split(",") if args.sets else list(named_sets())
    sets = {name: {f"{d:g}": walk(name, d) for d in durations} for name in names}
    emit({"durations_s": durations, "sets": sets}, args.json_out)


if __name__ == "__main__":
    main()
