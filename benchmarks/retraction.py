"""Swing-leg retraction as an ablation: what it changes on the referee and on the 60 s walk.

For every gain set of ``--gains`` and every retraction rate of ``--rates`` (rad/s, 0 = off, the
gain set as shipped; the onset ``--delay`` s after the swing leg is ready, ``[controller]
retraction = "release"``), prints JSON with, all measured in this one run:

* ``walk``: the 60 s walk's mean speed (m/s), cost of transport (eq. 9 over m g d), mean |torso
  pitch| (rad), steps, whether it fell, and the median swing-thigh angle at heel strike (rad);
* ``floor_steps``: per floor step height (keyed in mm, ``-30mm``) the phases of ``biped robustness``'s
  8 (eighths of step 5) it survives, out of 8 (20 s walks, the referee's other axes off);
* ``pushes``: the default push grid's largest push survived at every phase, forward and back (N s),
  and the cases survived out of those walked;
* ``mfpt``: per rough height (``--mfpt-heights``, +-H m, keyed in mm, ``+10mm``) the MFPT in steps with its 95 % interval
  (``--mfpt-seeds`` walks of up to ``--mfpt-duration`` s, seeds 0..N-1, as ``biped robustness --mfpt``).

It runs what ``biped robustness --gains X --config C.toml --floor-steps ... --push-impulses ...
--mfpt H`` runs, with ``C.toml`` holding ``[controller] retraction = "release"``,
``retraction_rate = R``: ``biped.experiments.robustness.robustness`` with the gain set's own
settings and the retraction keys over them.

Usage: python benchmarks/retraction.py [--gains robust-v1,upright] [--rates 0,1,2] [--json-out PATH]
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import numpy as np

from biped.control.gains import load_gain_set
from biped.experiments.metastability import MFPTConfig, mfpt
from biped.experiments.robustness import Grid, robustness
from biped.sim.axes import AXES
from biped.sim.config import SimConfig
from biped.sim.simulate import simulate

from _results import add_json_out, emit  # benchmarks/_results.py: --json-out

FLOOR_STEPS = (-0.03, -0.02, 0.015, 0.02)  # m, issue 17's target 5 and one step past each side


def _mm(metres: float) -> str:
    """A height as a key without a dot (the docs' results tables read dotted paths): -0.03 -> "-30mm"."""
    return f"{1e3 * metres:+g}mm"


def _config(gains, rate: float, delay: float) -> SimConfig:
    """The gain set's own settings (as the command line's), with retraction over them when rate > 0."""
    sim = SimConfig.for_gains(gains)
    if rate > 0:
        sim = dataclasses.replace(sim, controller=dataclasses.replace(
            sim.controller, retraction="release", retraction_rate=rate, retraction_delay=delay))  # fmt: skip
    return sim


def _thigh_at_touchdown(traj) -> float:
    """Median swing-thigh angle (rad from vertical) on the first tick the new support foot touches."""
    force = traj.contact_force
    touch = np.stack([force[:, 0] + force[:, 1], force[:, 2] + force[:, 3]], axis=1) > 1.0
    angles = []
    for k in (np.flatnonzero(np.diff(traj.support) != 0) + 1)[3:]:
        new, j = int(traj.support[k]), k
        while j > 0 and touch[j - 1, new]:
            j -= 1
        angles.append(traj.thigh[j, new])
    return round(float(np.median(angles)), 4) if angles else float("nan")


def walk(gains, sim: SimConfig) -> dict:
    traj = simulate(gains, duration=60.0, spec=sim.robot, controller=sim.controller, initial=sim.initial)
    s = traj.summary
    return {"fell": bool(s["fell"]), "balance_time_s": round(s["balance_time_s"], 2),
            "speed_mps": round(s["mean_speed_mps"], 4), "cot": round(s["cost_of_transport"], 4),
            "torso_pitch_rad": round(s["mean_abs_torso_pitch_rad"], 4), "steps": int(s["steps"]),
            "thigh_at_touchdown_rad": _thigh_at_touchdown(traj)}  # fmt: skip


def referee(gains, sim: SimConfig, workers: int | None) -> dict:
    off = {a.key: () for a in AXES.values() if a.refereed and a.name not in ("floor_step", "push")}
    grid = Grid(**{**off, "floor_steps": FLOOR_STEPS})
    result = robustness(gains, sim=sim, grid=grid, workers=workers)
    floor: dict[str, list[float]] = {}
    pushes = [0, 0]
    for case, res in result.cases:
        if case.kind == "floor_step" and case.value != 0:
            floor.setdefault(_mm(case.value), [])
            if res["survived"]:
                floor[_mm(case.value)].append(case.phase)
        elif case.kind == "push" and case.value != 0:
            pushes[0] += bool(res["survived"])
            pushes[1] += 1
    return {"nominal_survived": bool(result.nominal["survived"]),
            "floor_steps": {h: {"survived_phases": len(p), "of": len(grid.push_phases), "phases": p}
                            for h, p in floor.items()},
            "pushes": {"every_phase": result.pushes.get("overall"), "survived": pushes[0], "walked": pushes[1]}}  # fmt: skip


def metastability(gains, sim: SimConfig, height: float, seeds: int, duration: float, workers: int | None) -> dict:
    r = mfpt(gains, MFPTConfig(height=height, seeds=seeds, duration=duration), sim=sim, workers=workers)
    e = r.estimate
    return {"steps": round(e.estimate, 2), "low": round(e.low, 2), "high": round(e.high, 2), "falls": e.falls,
            "walks": e.episodes, "start_falls": e.start_falls, "line": str(r)}  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--gains", default="robust-v1,upright", help="comma-separated gain sets")
    parser.add_argument("--rates", default="0,1,2", help="retraction rates, rad/s, comma-separated (0: off)")
    parser.add_argument("--delay", type=float, default=0.0, help="s after the swing leg is ready (default 0)")
    parser.add_argument("--mfpt-heights", default="0.005,0.01", help="rough heights +-H m for the MFPT ('' none)")
    parser.add_argument("--mfpt-seeds", type=int, default=10)
    parser.add_argument("--mfpt-duration", type=float, default=60.0)
    parser.add_argument("--no-referee", action="store_true", help="skip the floor steps and pushes")
    parser.add_argument("--workers", type=int, default=None)
    add_json_out(parser)
    args = parser.parse_args()
    heights = [float(h) for h in args.mfpt_heights.split(",") if h]
    rows = []
    for name in args.gains.split(","):
        gains = load_gain_set(name).gains
        for rate in (float(r) for r in args.rates.split(",")):
            t = time.perf_counter()
            sim = _config(gains, rate, args.delay)
            row = {"gains": name, "retraction_rate": rate, "retraction_delay": args.delay if rate else None,
                   "walk": walk(gains, sim)}  # fmt: skip
            if not args.no_referee:
                row.update(referee(gains, sim, args.workers))
            row["mfpt"] = {_mm(h): metastability(gains, sim, h, args.mfpt_seeds, args.mfpt_duration, args.workers)
                           for h in heights}  # fmt: skip
            row["wall_s"] = round(time.perf_counter() - t, 1)
            rows.append(row)
    emit({"floor_steps_m": list(FLOOR_STEPS), "mfpt_seeds": args.mfpt_seeds, "mfpt_duration_s": args.mfpt_duration,
          "rows": rows}, args.json_out)  # fmt: skip


if __name__ == "__main__":
    main()
