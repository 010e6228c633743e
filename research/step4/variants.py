"""Step-feedback variants on the re-shipped robust (issue 17, helper step4): one JSON line per variant.

    nice -n 10 .venv/bin/python research/step4/variants.py VARIANT [VARIANT ...] [--seeds 20] [--no-grid]

A variant is modifiers joined by ``+`` over the product's design (``biped analyze --gains robust
--design-step-feedback``: theta_sp2, kpo, theta_sp3; Q = I, R = 10 I; saturation 4 input units; 30 s):

* ``base``: the product's design as it is (``off``: no step feedback at all, robust alone);
* ``r=R``, ``q=Q``: the LQR weights; ``lim=L``: the saturation in input units; ``dur=S``: the design's walk;
* ``p=a,b,c``: the parameters moved (among biped.experiments.step_feedback.INPUT_SCALE's);
* ``deadbeat``: instead of the LQR, the least-squares deadbeat gain K = pinv(B) A (A - B K is A's
  part outside B's range: the fastest the m inputs can cancel the state);
* ``x=F``: the gain (LQR or deadbeat) times F;
* ``tol=T``: the cycle's convergence tolerance the design needs (biped.experiments.cycle.TOLERANCE = 1
  scaled RMS unit; with the swing-foot clearance robust's tail jitters past 1 now and then, and the
  product refuses to design: this is ``biped analyze --tolerance T``'s ``tolerance=T``);
* ``cfg=FILE.toml``: a config over robust's settings ([controller] ...), for the design and every walk
  (e.g. research/rough3/push_off_step_refit.toml, target 6's best laws).

Each line: the design's model multipliers (open and closed loop), the measured max |Floquet| of the
closed loop (``biped analyze``, 30 s), the MFPT on +-1 cm (``biped robustness --mfpt 0.01``'s walks:
seeds 0..N-1, up to 120 s, 5 warm-up steps) and, unless ``--no-grid``, the pushes at every phase
(the referee's impulses up to +-6 N s at its 8 phases of step 5), the -3 / +1.5 cm floor steps at the 8
phases and the start speeds (the referee's values), each as ``biped robustness``'s default grid walks
them (20 s).  The designed table is written to research/step4/variants/<variant>.json (robust's gain
set with it), so a variant can be walked with the CLI: ``biped walk --gains research/step4/variants/X.json``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
import tomllib
from pathlib import Path

import numpy as np

from biped.analysis.step_control import dlqr
from biped.control.gains import load_gains
from biped.control.step_feedback import StepFeedbackConfig
from biped.errors import BipedError
from biped.experiments.cycle import analyze
from biped.experiments.metastability import MFPTConfig, mfpt
from biped.experiments.robustness import Grid, robustness
from biped.experiments.step_feedback import LIMIT_UNITS, PARAMS_DEFAULT, Q_WEIGHT, R_WEIGHT, design_step_feedback
from biped.experiments.artifacts import write_json
from biped.experiments.step_feedback import gain_set_with
from biped.sim.config import SimConfig
from biped.sim.section import N_MECHANICAL, SCALE, SECTION_NAMES

HERE = Path(__file__).resolve().parent
GAINS = "robust"
PUSHES = (-6.0, -5.0, -4.0, -3.5, -3.0, -2.0, -1.5, -1.0, -0.5, 0.5, 1.0, 1.5, 2.0, 3.0, 3.5, 4.0, 5.0, 6.0)  # N s
FLOOR = (-0.03, 0.015)  # m
STARTS = (0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.75, 0.8, 0.9, 1.0, 1.1, 1.2, 1.4)  # m/s, the referee's


def parse(spec: str) -> dict:
    v = {"off": False, "r": R_WEIGHT, "q": Q_WEIGHT, "lim": LIMIT_UNITS, "dur": 30.0, "p": PARAMS_DEFAULT,
         "deadbeat": False, "x": 1.0, "cfg": None, "tol": 1.0}  # fmt: skip
    for mod in spec.split("+"):
        if mod in ("base", ""):
            continue
        if mod in ("off", "deadbeat"):
            v[mod] = True
        elif "=" in mod:
            key, value = mod.split("=", 1)
            if key not in v:
                raise SystemExit(f"unknown modifier {mod!r} in {spec!r}")
            v[key] = tuple(value.split(",")) if key == "p" else value if key == "cfg" else float(value)
        else:
            raise SystemExit(f"unknown modifier {mod!r} in {spec!r}")
    return v


def base_sim(cfg: str | None) -> SimConfig:
    tables = None
    if cfg:
        with open(cfg, "rb") as f:
            data = tomllib.load(f)
        tables = {k: data[k] for k in ("robot", "controller", "initial") if k in data}
    sim = SimConfig.for_gains(GAINS, tables)
    return dataclasses.replace(sim, controller=dataclasses.replace(sim.controller, step_feedback=None))


def design(v: dict, sim: SimConfig) -> tuple[StepFeedbackConfig | None, dict]:
    if v["off"]:
        return None, {}
    d = design_step_feedback(GAINS, params=v["p"], sim=sim, duration=v["dur"], q=v["q"], r=v["r"], limit_units=v["lim"],
                             tolerance=v["tol"])  # fmt: skip
    info = {"state_dimension": int(d.a.shape[0]), "model_open": d.lqr.max_open_loop}
    if v["deadbeat"]:
        k = np.linalg.pinv(d.b) @ d.a
    else:
        k = d.lqr.gain
    k = v["x"] * k
    closed = np.linalg.eigvals(d.a - d.b @ k)
    info["model_closed"] = float(max(abs(closed)))
    scale = d.input_scale
    physical = (scale[:, None] * k) @ d.directions.T / SCALE[:N_MECHANICAL]
    config = dataclasses.replace(d.config, gain=tuple(tuple(float(x) for x in row) for row in physical))
    d.config = config
    return config, {**info, "design": d}


def grid_only(**given) -> Grid:
    from biped.experiments.robustness import _GRID_AXES

    return Grid(**{a.key: given.get(a.key, ()) for a in _GRID_AXES})


def measure(spec: str, seeds: int, with_grid: bool) -> dict:
    t0 = time.time()
    v = parse(spec)
    sim = base_sim(v["cfg"])
    line: dict = {"variant": spec}
    try:
        config, info = design(v, sim)
    except BipedError as exc:
        return {**line, "designed": False, "why": str(exc)}
    d = info.pop("design", None)
    line.update(info)
    if config is not None:
        sim = dataclasses.replace(sim, controller=dataclasses.replace(sim.controller, step_feedback=config))
        out = HERE / "variants" / (spec.replace("/", "_").replace("=", "-").replace(",", "-") + ".json")
        out.parent.mkdir(exist_ok=True)
        data = gain_set_with(GAINS, d, source=GAINS, path=str(out.relative_to(HERE.parent.parent)))
        data["step_feedback_design"].update(variant=spec, max_closed_loop=info["model_closed"], config=v["cfg"])
        write_json(out, data)
        line["gain_set"] = str(out.relative_to(HERE.parent.parent))
    gains = load_gains(GAINS)
    cyc = analyze(gains, sim=sim, local=False, tolerance=v["tol"])
    line["floquet_30s"] = cyc.max_floquet
    line["cycle"] = cyc.reason
    m = mfpt(gains, MFPTConfig(height=0.01, seeds=seeds), sim=sim, executor="serial")
    e = m.estimate
    line["mfpt"] = {"estimate": e.estimate, "low": e.low, "high": e.high, "falls": e.falls, "seeds": seeds,
                    "steps": [w["steps"] for w in m.walks]}  # fmt: skip
    if with_grid:
        ref = robustness(gains, sim=sim, grid=grid_only(push_impulses=PUSHES, floor_steps=FLOOR, start_speeds=STARTS),
                         executor="serial").to_dict()  # fmt: skip
        phases = {k: p for k, p in ref["largest_push_Ns"].items() if k != "overall"}
        fw, bw = [p["forward"] for p in phases.values()], [p["backward"] for p in phases.values()]
        line["pushes_every_phase_Ns"] = {"forward": None if None in fw else min(fw), "backward": None if None in bw else max(bw)}
        line["pushes_survived"] = sum(c["survived"] for c in ref["cases"] if c["kind"] == "push")
        floor: dict = {}
        for c in ref["cases"]:
            if c["kind"] == "floor_step":
                s = floor.setdefault(f"{1e3 * c['value']:+g}mm", [0, 0])
                s[0] += bool(c["survived"])
                s[1] += 1
        line["floor_steps_phases"] = {k: f"{s}/{n}" for k, (s, n) in sorted(floor.items())}
        line["start_speed"] = ref["ranges"]["start_speed"]
    line["wall_s"] = round(time.time() - t0, 1)
    return line


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("variants", nargs="+")
    p.add_argument("--seeds", type=int, default=20, help="MFPT walks (default 20, the referee's)")
    p.add_argument("--no-grid", action="store_true", help="the MFPT only")
    p.add_argument("--out", default=str(HERE / "variants.jsonl"), help="JSON lines appended here")
    a = p.parse_args(argv)
    for spec in a.variants:
        line = measure(spec, a.seeds, not a.no_grid)
        print(json.dumps(line), flush=True)
        with open(a.out, "a") as f:
            f.write(json.dumps(line) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
