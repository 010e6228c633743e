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
import importlib.util
import json
from pathlib import Path

# The measurement itself (a config of [controller] keys, the push grid and the walk) is research/ankle/sweep.py's.
_spec = importlib.util.spec_from_file_location("ankle_sweep", Path(__file__).parents[1] / "ankle" / "sweep.py")
_ankle_sweep = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_ankle_sweep)


def controller_keys(mode: str, gain: float, below: float, ref: float | None, po: float | None = None,
                    po_ref: float | None = None) -> dict:
    """The [controller] keys of one setting, in the order the config lists them."""
    keys = {}
    if mode != "off":
        keys.update(swing_timing=mode, swing_timing_gain=gain, swing_timing_gain_below=below)
        if ref is not None:
            keys["swing_timing_ref"] = ref
    if po is not None:
        keys.update(push_off_timing="stance-rate", push_off_timing_gain=po)
        if po_ref is not None:
            keys["push_off_timing_ref"] = po_ref
    return keys


def measure(name: str, mode: str, gain: float, below: float, ref: float | None, walk: float,
            po: float | None = None, po_ref: float | None = None) -> dict:
    measured = _ankle_sweep.measure(name, controller_keys(mode, gain, below, ref, po, po_ref), walk)
    del measured["gains"], measured["controller"]
    return {"gains": name, "swing_timing": mode, "gain": gain, "gain_below": below, "ref": ref,
            "push_off_timing_gain": po, "push_off_timing_ref": po_ref, **measured}  # fmt: skip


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
