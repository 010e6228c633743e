"""How joint damping trades learnability against the cost of transport.

For each robot damping configuration (hip, knee, ankle damping in N m s/rad,
both sides alike) this script measures, and prints as JSON:

* ``random``: of ``--samples`` random gain sets around the named sets
  (``walker``, ``learned``, ``paper`` in turn; each gain times
  exp(U(-0.7, 0.7)), as benchmarks/variants.py), how many *walk* 20 s (no
  fall, at least one step per second, at least 0.1 m/s, no joint out of
  range), and the cost of transport (eq. 9 work / m g d), speed and energy
  audit of those that do; ``up_5.5s`` counts those still up after 5.5 s;
* ``auto``: the same for ``--samples`` samples of the automatic start's
  ranges (biped.experiments.autostart.sample_gains: drawn from the robot's
  numbers, not from a named set);
* ``learn``: what a fixed budget of learning reaches, ``biped learn
  --config C --start auto --optimizer cma --max-evals 600 --seed K`` for
  each of ``--seeds``, and how the learned gains then walk 20 s and 60 s
  (fall time, speed, cost of transport, energy audit).

The same samples (same seeds) are used for every configuration.  Results
are cached per configuration and part under ``--out`` (default
runs/damping), so an interrupted run resumes where it stopped.

Usage: nice -n 15 python benchmarks/damping.py [--configs NAME,...] [--parts random,auto,learn]
       [--samples 120] [--seeds 0,1,2] [--max-evals 600] [--workers 2] [--out runs/damping]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import statistics
import subprocess
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from biped.control.gains import Gains, load_gains
from biped.experiments.autostart import sample_gains
from biped.robot.spec import RobotSpec
from biped.sim.simulate import simulate

#: name -> (hip, knee, ankle) damping, N m s/rad
CONFIGS = {
    "today-2": (2.0, 2.0, 2.0),
    "hip-0.5": (0.5, 2.0, 2.0),
    "all-0.5": (0.5, 0.5, 0.5),
    "all-0.3": (0.3, 0.3, 0.3),
    "all-0.1": (0.1, 0.1, 0.1),
    "all-0.03": (0.03, 0.03, 0.03),
    "geared-0.3-knee-0.05": (0.3, 0.05, 0.3),
    "geared-0.3-knee-1": (0.3, 1.0, 0.3),
    "geared-0.1-knee-0.05": (0.1, 0.05, 0.1),
}
AROUND = ("walker", "learned", "paper")
SPREAD = 0.7  # log-uniform spread of the random gains around a named set
SEED = 5  # the random and auto samples' seed
DURATION = 20.0  # s
LONG = 60.0  # s, the learned gains' long walk


def spec_for(name: str) -> RobotSpec:
    hip, knee, ankle = CONFIGS[name]
    return dataclasses.replace(RobotSpec(), hip_damping=hip, knee_damping=knee, ankle_damping=ankle)


def walks(summary: dict, duration: float) -> bool:
    return (
        not summary["fell"]
        and summary["steps"] >= duration
        and summary["mean_speed_mps"] >= 0.1
        and not summary["joints_out_of_range"]
    )


def _walk(args) -> dict:
    vector, spec, duration = args
    s = simulate(Gains.from_vector(vector), duration=duration, spec=spec, record="fitness").summary
    return {"walks": walks(s, duration), **_brief(s)}


def _brief(s: dict) -> dict:
    audit = s["energy_audit"] or {}
    return {
        "fell": s["fell"],
        "balance_time_s": round(s["balance_time_s"], 3),
        "steps": s["steps"],
        "mean_speed_mps": round(s["mean_speed_mps"], 4),
        "cost_of_transport": None if s["cost_of_transport"] is None else round(s["cost_of_transport"], 4),
        "foot_flat_fraction": round(s["foot_flat_fraction"], 3),
        "joints_out_of_range": s["joints_out_of_range"],
        "motor_positive_J": round(audit.get("motor_positive_J", 0.0), 2),
        "damping_J": round(audit.get("damping_J", 0.0), 2),
        "remainder_J": round(audit.get("remainder_J", 0.0), 2),
    }


def _stats(rows: list[dict]) -> dict:
    walkers = [r for r in rows if r["walks"]]
    out = {
        "samples": len(rows),
        "walkers": len(walkers),
        "up_5.5s": sum(1 for r in rows if r["balance_time_s"] >= 5.5),  # still up after the paper's episode
        "balance_time_median_s": statistics.median(r["balance_time_s"] for r in rows),
    }
    if walkers:
        cot = sorted(r["cost_of_transport"] for r in walkers)
        out["cost_of_transport"] = {"min": cot[0], "median": statistics.median(cot), "max": cot[-1]}
        out["speed_median_mps"] = statistics.median(r["mean_speed_mps"] for r in walkers)
        out["damping_share_median"] = statistics.median(r["damping_J"] / r["motor_positive_J"] for r in walkers)
        out["remainder_share_median"] = statistics.median(r["remainder_J"] / r["motor_positive_J"] for r in walkers)
        best = min(walkers, key=lambda r: r["cost_of_transport"])
        out["lowest_cost_walker"] = best
    return out


def random_samples(n: int) -> np.ndarray:
    rng = np.random.default_rng(SEED)
    bases = [load_gains(name).to_vector() for name in AROUND]
    return np.array([bases[k % len(bases)] * np.exp(rng.uniform(-SPREAD, SPREAD, size=13)) for k in range(n)])


def auto_samples(n: int) -> np.ndarray:
    return sample_gains(np.random.default_rng(SEED), n)


def _sampled(name: str, part: str, samples: np.ndarray, pool) -> dict:
    spec = spec_for(name)
    rows = list(pool.map(_walk, [(v, spec, DURATION) for v in samples], chunksize=4))
    for k, r in enumerate(rows):
        r["index"] = k
    return {**_stats(rows), "rows": rows}


def _config_toml(name: str, folder: Path) -> Path:
    hip, knee, ankle = CONFIGS[name]
    path = folder / f"{name}.toml"
    path.write_text(f"[robot]\nhip_damping = {hip}\nknee_damping = {knee}\nankle_damping = {ankle}\n")
    return path


def _learned(name: str, seeds: list[int], max_evals: int, workers: int, folder: Path) -> dict:
    spec = spec_for(name)
    config = _config_toml(name, folder)
    runs = []
    for seed in seeds:
        out = folder / f"{name}-learn-s{seed}"
        if not (out / "best.json").exists():
            cmd = [sys.executable, "-m", "biped", "learn", "--config", str(config), "--start", "auto",
                   "--optimizer", "cma", "--max-evals", str(max_evals), "--seed", str(seed), "--workers", str(workers),
                   "--no-render", "--quiet", "--out", str(out)]  # fmt: skip
            if (out / "journal.sqlite").exists():
                cmd = [sys.executable, "-m", "biped", "learn", "--resume", str(out), "--no-render", "--quiet"]
            done = subprocess.run(cmd, capture_output=True, text=True)
            if done.returncode != 0:
                runs.append({"seed": seed, "error": done.stderr.strip().splitlines()[-1:]})
                continue
        best = json.loads((out / "best.json").read_text())
        gains = load_gains(str(out / "best.json"))
        row = {"seed": seed, "F_t": best["fitness"]["F_t"], "episode": _brief(best["summary"])}
        for duration in (DURATION, LONG):
            s = simulate(gains, duration=duration, spec=spec, record="fitness").summary
            row[f"walk_{duration:g}s"] = {"walks": walks(s, duration), **_brief(s)}
        runs.append(row)
    ok = [r for r in runs if "error" not in r]
    return {
        "runs": runs,
        "walk_5.5s": sum(1 for r in ok if not r["episode"]["fell"]),
        "walk_20s": sum(1 for r in ok if r["walk_20s"]["walks"]),
        "walk_60s": sum(1 for r in ok if r["walk_60s"]["walks"]),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--configs", default=",".join(CONFIGS))
    parser.add_argument("--parts", default="random,auto,learn")
    parser.add_argument("--samples", type=int, default=120)
    parser.add_argument("--seeds", default="0,1,2")
    parser.add_argument("--max-evals", type=int, default=600)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", default="runs/damping")
    args = parser.parse_args()
    folder = Path(args.out)
    folder.mkdir(parents=True, exist_ok=True)
    names = args.configs.split(",")
    unknown = [n for n in names if n not in CONFIGS]
    if unknown:
        parser.error(f"unknown configuration(s) {', '.join(unknown)}; choose from {', '.join(CONFIGS)}")
    parts = args.parts.split(",")
    samples = {"random": random_samples(args.samples), "auto": auto_samples(args.samples)}
    result: dict = {"samples": args.samples, "duration_s": DURATION, "spread": SPREAD, "around": AROUND, "seed": SEED}
    with ProcessPoolExecutor(max_workers=args.workers) as pool:
        for name in names:
            entry = {"damping_hip_knee_ankle": CONFIGS[name]}
            for part in parts:
                cache = folder / f"{name}-{part}-{args.samples if part != 'learn' else args.max_evals}.json"
                if cache.exists():
                    entry[part] = json.loads(cache.read_text())
                    if part != "learn":  # the statistics are recomputed from the cached rows
                        entry[part] = {**_stats(entry[part]["rows"]), "rows": entry[part]["rows"]}
                    continue
                if part == "learn":
                    value = _learned(name, [int(s) for s in args.seeds.split(",")], args.max_evals, args.workers, folder)
                else:
                    value = _sampled(name, part, samples[part], pool)
                cache.write_text(json.dumps(value, indent=1))
                entry[part] = value
            result[name] = entry
    for name in names:  # the per-sample rows stay in the cache files
        for part in ("random", "auto"):
            if part in result[name]:
                result[name][part] = {k: v for k, v in result[name][part].items() if k != "rows"}
    print(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
