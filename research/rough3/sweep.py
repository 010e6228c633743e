"""MFPT on rough ground of robust-hold (or any gain set) with controller keys over a config, one JSON line per variant.

    python research/rough3/sweep.py "clear" "clear+pos" "clear+pos+push_off_step_gain=-30" --seeds 60

A variant is ``+``-joined modifiers over the gain set's [controller] table, key by key (the gain set's own
learned keys are inherited, as a config's [controller] table is):

* ``clear``: the swing-foot clearance, push_off_end = "toe-off", swing_foot_pitch = -0.05
  (research/rough3/clearance.toml);
* ``pos``: the push-off step law at -60 N m/rad per s, ref 0.66 s, limit 8 (research/rough3/push_off_step.toml
  without the clearance keys);
* ``KEY=VALUE``: any controller key (a number if it parses as one); ``none``: nothing.

The walks are biped robustness --mfpt's (biped.experiments.metastability.mfpt: seeds 0..N-1, up to 120 s,
5 warm-up steps on the flat), run serially; the line has the estimate over all N walks and over the first 20,
which is what ``biped robustness --gains G --config C.toml --mfpt H --mfpt-only`` reports.
"""

from __future__ import annotations

import argparse
import importlib.util
import sys
from pathlib import Path

from biped.control.gains import load_gains

HERE = Path(__file__).resolve().parent


def _load(name: str, path: Path):
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


#: research/rough/timing/sweep.py: its KEY=VALUE modifier, its MFPT line's entries and its JSON-line output
_timing = _load("rough_timing_sweep", HERE.parent / "rough" / "timing" / "sweep.py")
CLEAR = {"push_off_end": "toe-off", "swing_foot_pitch": -0.05}
POS = {"push_off_step": "duration", "push_off_step_gain": -60.0, "push_off_step_ref": 0.66, "push_off_step_limit": 8.0}


def parse(spec: str) -> dict:
    """The controller keys of a variant spec."""
    controller: dict = {}
    for mod in spec.split("+"):
        if mod == "clear":
            controller.update(CLEAR)
        elif mod == "pos":
            controller.update(POS)
        elif mod == "none":
            pass
        elif "=" in mod:
            controller.update(_timing.key_value(mod))
        else:
            raise SystemExit(f"unknown modifier {mod!r} in {spec!r}")
    return controller


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("variants", nargs="+")
    parser.add_argument("--gains", default="robust-hold")
    parser.add_argument("--height", type=float, default=0.01)
    parser.add_argument("--seeds", type=int, default=60)
    parser.add_argument("--out", default=str(HERE / "sweep.jsonl"), help="JSON lines appended here")
    args = parser.parse_args(argv)
    gains = load_gains(args.gains)
    for spec in args.variants:
        controller = parse(spec)
        line = {"variant": spec, "gains": args.gains, "controller": controller, "height": args.height,
                "seeds": args.seeds, **_timing.measure(gains, controller, args.height, args.seeds)}  # fmt: skip
        _timing.emit(line, args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
