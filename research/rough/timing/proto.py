"""A prototype per-step law on rough ground: parameters moved by the previous step's duration.

    python research/rough/timing/proto.py rfs+clear theta_sp2:0.2 omega_sp2:-5 --ref 0.66 --limit 3
    python research/rough/timing/proto.py rfs+clear omega_sp2:-20 --signal length --ref 0.42 --seeds 20

At the first tick after every support exchange k (from the second on), with T the duration of the
step that just ended (the time since the exchange before), each named parameter p of
biped.control.layout.PARAMS is moved for the step that follows by

    offset_p = clip(c_p (T - ref), -limit_p, limit_p)      (limit_p = limit x |c_p| x 0.1 s)

or, with --signal length, T the step length that exchange ended (m, the new support ankle ahead of
the old, from the section point's joint angles)

and held until the next exchange (a biped.control.modulation.OffsetModulator, as the step feedback
is).  The walks are the MFPT's (research/rough/timing/sweep.py's variant spec for the gain set and
its controller keys; seeds 0..N-1, up to 120 s, 5 warm-up steps), run serially with the modulator
passed to biped.simulate.  One JSON line per run, appended to research/rough/timing/proto.jsonl.
This is research code: the law is not a [controller] setting.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from sweep import emit, parse  # noqa: E402

from biped.analysis.metastability import estimate_mfpt  # noqa: E402
from biped.control.gains import load_gains  # noqa: E402
from biped.control.modulation import OffsetModulator  # noqa: E402
from biped.experiments.metastability import MFPTConfig, RoughWalk, rough_start  # noqa: E402
from biped.sim.config import SimConfig  # noqa: E402
from biped.sim.section import COORDINATES  # noqa: E402
from biped.sim.simulate import simulate  # noqa: E402


I = {name: i for i, name in enumerate(COORDINATES)}


def step_length(section, thigh, shank) -> float:
    """m, the new support ankle ahead of the old at an exchange, from its section point (physics.leg_values' geometry)."""
    pitch = section[I["pitch"]]

    def ahead(hip, knee):  # the ankle ahead of the hip
        return thigh * np.sin(hip - pitch) + shank * np.sin(hip - pitch - knee)

    return float(ahead(section[I["support_hip"]], section[I["support_knee"]])
                 - ahead(section[I["swing_hip"]], section[I["swing_knee"]]))  # fmt: skip


class PreviousStep(OffsetModulator):
    """Offsets c (s - ref), s the previous step's duration (or length), set at each exchange for the next step."""

    def __init__(self, names, coefficients, ref, limits, signal="duration", legs=(0.25, 0.25)):
        super().__init__(names)
        self.c, self.ref, self.limits = np.asarray(coefficients, float), float(ref), np.asarray(limits, float)
        self.signal, self.legs = signal, legs
        self.durations: list[float] = []

    def reset(self, params0):
        super().reset(params0)
        self._now = 0.0
        self._last = None
        self._pending = False
        self.durations = []

    def at_exchange(self, section, params):
        self._pending = True
        if self.signal == "length":
            self._pending = False
            if self._last is not None:
                length = step_length(section, *self.legs)
                self.durations.append(length)
                self.apply(params, np.clip(self.c * (length - self.ref), -self.limits, self.limits))
            self._last = 0.0

    def at_tick(self, tick, time, params):
        if self._pending:  # the exchange's own tick: its time is the exchange's
            self._pending = False
            if self._last is not None:
                duration = time - self._last
                self.durations.append(duration)
                self.apply(params, np.clip(self.c * (duration - self.ref), -self.limits, self.limits))
            self._last = time


@dataclasses.dataclass(frozen=True)
class Walk:
    runner: RoughWalk
    law: tuple

    def __call__(self, seed):
        names, c, ref, limits, signal = self.law
        kwargs = self.runner.sim.nominal().replace(duration=self.runner.duration, push=None).kwargs
        kwargs["terrain"] = self.runner.terrain(seed)
        spec = self.runner.sim.robot
        # no terms: the plain walk (an empty PreviousStep walks bit for bit the same)
        mods = [PreviousStep(names, c, ref, limits, signal, (spec.thigh_length, spec.shank_length))] if names else None
        s = simulate(self.runner.gains, record="fitness", modulators=mods, **kwargs).summary
        return {"seed": seed, "steps": int(s["steps"]), "fell": bool(s["fell"])}


def mfpt_walk(gains, controller: dict, law: tuple, height: float, seeds: int) -> tuple[Walk, MFPTConfig]:
    """The MFPT's walk of ``gains`` with ``controller`` over its table and ``law``'s terms, and its config."""
    sim = SimConfig.for_gains(gains, {"controller": controller} if controller else None)
    config = MFPTConfig(height=height, seeds=seeds)
    start, _ = rough_start(gains, sim, config.warmup)
    return Walk(RoughWalk(gains, sim, config.height, config.duration, config.extent, start), law), config


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("variant")
    parser.add_argument("terms", nargs="*", help="PARAM:COEFFICIENT (the parameter's unit per s)")
    parser.add_argument("--signal", choices=("duration", "length"), default="duration",
                        help="what the law reads: the previous step's duration (s) or length (m)")
    parser.add_argument("--ref", type=float, required=True, help="s (or m), the step duration (length) at which nothing moves")
    parser.add_argument("--limit", type=float, default=3.0, help="each offset's bound, in units of |c| x 0.1 s (or m)")
    parser.add_argument("--height", type=float, default=0.01)
    parser.add_argument("--seeds", type=int, default=60)
    parser.add_argument("--out", default=str(Path(__file__).resolve().parent / "proto.jsonl"))
    args = parser.parse_args(argv)
    name, controller, _ = parse(args.variant)
    names = [t.split(":")[0] for t in args.terms]
    c = [float(t.split(":")[1]) for t in args.terms]
    limits = [args.limit * abs(v) * 0.1 for v in c]
    walk, config = mfpt_walk(load_gains(name), controller, (names, c, args.ref, limits, args.signal), args.height, args.seeds)
    t0 = time.time()
    walks = [walk(seed) for seed in range(args.seeds)]
    est = estimate_mfpt([w["steps"] for w in walks], [w["fell"] for w in walks], warmup=config.warmup)
    first = estimate_mfpt([w["steps"] for w in walks[:20]], [w["fell"] for w in walks[:20]], warmup=config.warmup)
    line = {"variant": args.variant, "signal": args.signal, "terms": args.terms, "ref": args.ref, "limit": args.limit, "seeds": args.seeds,
            "estimate": est.estimate, "low": est.low, "high": est.high, "falls": est.falls,
            "first20": {"estimate": first.estimate, "low": first.low, "high": first.high},
            "steps": [w["steps"] for w in walks], "wall_s": round(time.time() - t0)}  # fmt: skip
    emit(line, args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
