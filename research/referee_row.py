"""One row of issue 17's targets table for a gain set, from the product's own commands.

    python research/referee_row.py GAINS [--config C.toml] [--mfpt H] [--out FILE.json]

Runs, one after the other, each as a ``biped`` process (``sys.executable -m biped``):

* ``biped walk --gains GAINS [--config C] --duration 60 --json``: target 1 (mean |torso pitch|)
  and 2 (speed, cost of transport, joints out of range); the positive-work cost of transport is
  the walk's ``energy_audit.motor_positive_J`` over m g d (m the robot's total mass from
  ``biped model --spec``);
* ``biped robustness --gains GAINS [--config C] --json``: the referee's default grid (20 s walks:
  pushes at eighths of step 5, slopes, masses, torso masses, start speeds, frictions, motor
  strengths, floor steps, rough ground); target 3 (the largest push survived at *every* phase,
  the least of the phases' forward and backward pushes), target 4 (start speeds), target 5
  (the -3 cm and +1.5 cm floor steps: phases survived out of 8) and the cases survived;
* ``biped robustness --gains GAINS [--config C] --json --mfpt H --mfpt-only``: target 6 (MFPT in
  steps on rough ground of +-H m, 20 walks of up to 120 s, with its 95 % interval).

Prints one JSON object; ``--out`` writes it as a results document (docs/results/*.json: the command,
when, the load average and the result).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time

from biped.control.gains import load_gain_set
from biped.outputs import command_line, results_document, write_text
from biped.sim.config import SimConfig


def biped(*args: str) -> dict:
    out = subprocess.run([sys.executable, "-m", "biped", *args], check=True, capture_output=True, text=True).stdout
    return json.loads(out)


def row(gains: str, config: str | None, mfpt: float | None) -> dict:
    extra = ["--config", config] if config else []
    t0 = time.time()
    walk = biped("walk", "--gains", gains, *extra, "--duration", "60", "--json")
    spec = SimConfig.for_gains(load_gain_set(gains)).robot  # the [robot] of a --config is not used here
    mass, g = spec.total_mass, spec.gravity
    d = walk["distance_m"]
    positive = walk["energy_audit"]["motor_positive_J"] / (mass * g * d) if d > 0 else None
    ref = biped("robustness", "--gains", gains, *extra, "--json")
    phases = {k: v for k, v in ref["largest_push_Ns"].items() if k != "overall"}
    forward = [v["forward"] for v in phases.values()]
    backward = [v["backward"] for v in phases.values()]
    floor = {}
    for c in ref["cases"]:
        if c["kind"] == "floor_step":
            key = f"{1e3 * c['value']:+g}mm"
            floor.setdefault(key, [0, 0])
            floor[key][0] += bool(c["survived"])
            floor[key][1] += 1
    out = {
        "gains": gains,
        "config": config,
        "walk_60s": {"fell": walk["fell"], "balance_time_s": round(walk["balance_time_s"], 2),
                     "speed_mps": round(walk["mean_speed_mps"], 4), "cot": round(walk["cost_of_transport"], 4),
                     "positive_work_cot": None if positive is None else round(positive, 4),
                     "joints_out_of_range": walk.get("joints_out_of_range"),
                     "torso_pitch_rad": round(walk["mean_abs_torso_pitch_rad"], 4)},
        # no phase at all (a gait that falls before the pushed step): nothing survived at every phase
        "pushes_every_phase_Ns": {"forward": min(forward) if forward and None not in forward else None,
                                  "backward": max(backward) if backward and None not in backward else None},
        "floor_steps_phases": {k: f"{s}/{n}" for k, (s, n) in sorted(floor.items())},
        "ranges": ref["ranges"],
        "cases_survived": sum(bool(c["survived"]) for c in ref["cases"]),
        "cases": len(ref["cases"]),
        "failed": [f"{c['kind']} {c['value']:+g}" + ("" if c.get("phase") is None else f" @{c['phase']:g}")
                   + ("" if c.get("seed") is None else f" seed {c['seed']}") for c in ref["cases"] if not c["survived"]],
    }
    if mfpt is not None:
        m = biped("robustness", "--gains", gains, *extra, "--json", "--mfpt", str(mfpt), "--mfpt-only")
        meta = m["metastability"]
        out["mfpt"] = {"height_m": meta["height_m"], "summary": meta["summary"],
                       **{k: meta["mfpt"][k] for k in ("estimate", "low", "high", "falls", "episodes", "steps")}}
    out["wall_s"] = round(time.time() - t0, 1)
    return out


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("gains")
    p.add_argument("--config")
    p.add_argument("--mfpt", type=float)
    p.add_argument("--out")
    a = p.parse_args(argv)
    result = row(a.gains, a.config, a.mfpt)
    print(json.dumps(result, indent=1))
    if a.out:
        command = command_line("research/referee_row.py", sys.argv[1:] if argv is None else argv, drop="--out")
        write_text(a.out, json.dumps(results_document(result, command=command), indent=1) + "\n")


if __name__ == "__main__":
    main()
