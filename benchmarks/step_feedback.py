"""Step-to-step feedback as an ablation: Floquet multipliers and the referee, with and without it.

For each gain set, up to four variants of the same gains:

* ``as shipped``: its own controller (robust-v1: with its swing-hip balance feedback);
* ``+ step feedback``: the same, with the DLQR step feedback designed on its limit cycle
  (biped.experiments.step_feedback, the defaults of ``biped analyze --design-step-feedback``);
* ``balance off`` and ``balance off + step feedback``, for a set with balance feedback: the
  step feedback is designed on the balance-off walk's own cycle, when it has one.

For each variant it prints the measured max |Floquet multiplier| (``biped analyze``'s over 30 s
and over 60 s, with their 16-84 % intervals; of the closed loop when the feedback is on), the design's predicted open- and closed-loop ones, and the
referee's verdicts (``biped robustness``'s default grid, 20 s walks): cases survived, the largest
push survived at every phase, the contiguous ranges.

    nice -n 10 python benchmarks/step_feedback.py --gains robust-v1 learned --json-out docs/results/step_feedback.json
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from typing import Any

from _results import add_json_out, emit

from biped.control.gains import load_gain_set
from biped.errors import BipedError
from biped.experiments.cycle import analyze
from biped.experiments.robustness import robustness
from biped.experiments.step_feedback import design_step_feedback
from biped.sim.config import SimConfig


def _controller(sim: SimConfig, **changes) -> SimConfig:
    return dataclasses.replace(sim, controller=dataclasses.replace(sim.controller, **changes))


def _measure(gains, sim: SimConfig, *, executor: str, workers: int | None, duration: float) -> dict[str, Any]:
    cycle = analyze(gains, sim=sim, local=False)
    longer = analyze(gains, sim=sim, local=False, duration=60.0)
    ref = robustness(gains, sim=sim, duration=duration, executor=executor, workers=workers).to_dict()
    pushes = [c for c in ref["cases"] if c["kind"] == "push"]
    return {
        "walks": not cycle.summary["fell"],
        "cycle": cycle.reason,
        "max_floquet": cycle.max_floquet,
        "max_floquet_interval": cycle.max_floquet_interval,
        "tail_band": cycle.band,
        "max_floquet_60s": longer.max_floquet,
        "max_floquet_interval_60s": longer.max_floquet_interval,
        "referee": {
            "cases": len(ref["cases"]),
            "survived": sum(c["survived"] for c in ref["cases"]),
            "pushes": len(pushes),
            "pushes_survived": sum(c["survived"] for c in pushes),
            "largest_push_Ns": (ref["largest_push_Ns"] or {}).get("overall") or {"forward": None, "backward": None},
            "ranges": ref["ranges"],
            "nominal_survived": ref["nominal"]["survived"],
        },
    }


def _variant(gains, sim: SimConfig, name: str, *, step: bool, args) -> dict[str, Any]:
    t0 = time.perf_counter()
    out: dict[str, Any] = {"variant": name}
    if step:
        try:
            design = design_step_feedback(gains, sim=sim, duration=args.design_duration)
        except BipedError as exc:
            return {**out, "designed": False, "why": str(exc)}
        out["design"] = {
            "state_dimension": int(design.a.shape[0]),
            "params": list(design.params),
            "predicted_max_open_loop": design.lqr.max_open_loop,
            "predicted_max_closed_loop": design.lqr.max_closed_loop,
            "predicted_closed_loop": [abs(v) for v in design.lqr.closed_loop],
            "limit": list(design.config.limit),
        }
        sim = _controller(sim, step_feedback=design.config)
    out.update(_measure(gains, sim, executor=args.executor, workers=args.workers, duration=args.duration))
    out["wall_s"] = round(time.perf_counter() - t0, 1)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--gains", nargs="+", default=["robust-v1"], help="gain sets (default robust-v1)")
    parser.add_argument("--duration", type=float, default=20.0, help="s, every referee walk (default 20)")
    parser.add_argument("--executor", default="serial", help="serial (default) or process")
    parser.add_argument("--workers", type=int, default=None)
    parser.add_argument("--design-duration", type=float, default=30.0,
                        help="s of walking the design finds the limit cycle on (default 30, as biped analyze)")
    add_json_out(parser)
    args = parser.parse_args()
    result: dict[str, Any] = {}
    for name in args.gains:
        gains = load_gain_set(name).gains
        sim = _controller(SimConfig.for_gains(gains), step_feedback=None)
        rows = [_variant(gains, sim, "as shipped", step=False, args=args),
                _variant(gains, sim, "+ step feedback", step=True, args=args)]  # fmt: skip
        if sim.controller.balance_feedback != "off":
            off = _controller(sim, balance_feedback="off")
            rows += [_variant(gains, off, "balance off", step=False, args=args),
                     _variant(gains, off, "balance off + step feedback", step=True, args=args)]  # fmt: skip
        result[name] = rows
        result[f"{name} gains"] = gains.to_dict()  # what was measured, should the named set change later
    emit(result, args.json_out)


if __name__ == "__main__":
    main()
