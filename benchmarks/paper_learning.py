"""The paper's learning (``biped learn`` with its defaults): wall time with and without evaluating ahead.

Runs the default learning (p0, W = [3 2 1 1], the paper's Powell, 318
simulations) on a 2-worker process pool, alternating "sequential" (the
loop hands the pool only the points the algorithm asks for) and "ahead"
(idle workers evaluate the points it may ask for next), each into a fresh
journal, with a warm kernel cache; checks that both end in the shipped
``paper`` gains and that the journals hold the same points and values in the
same order; then times one first run in a fresh process with an empty kernel
cache (the compile).  Prints JSON.

    python benchmarks/paper_learning.py [--rounds 3] [--workers 2]
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from _results import add_json_out, emit  # benchmarks/_results.py: --json-out for the docs


def learn_once(folder: Path, *, ahead: bool, workers: int) -> dict:
    from biped.control.gains import load_gains
    from biped.experiments.config import LearnConfig
    from biped.experiments.journal import Journal
    from biped.experiments.learn import run_learning

    with Journal(folder / "journal.sqlite") as journal:
        t0 = time.perf_counter()
        result = run_learning(LearnConfig(workers=workers), journal=journal, evaluate_ahead=ahead)
        wall = time.perf_counter() - t0
        rows = [(r["gains"], r["fitness"]["F_t"]) for r in journal.rows()]
    return {
        "wall_s": wall,
        "nfev": result.nfev,
        "ahead": list(result.optimizer.ahead),
        "matches_shipped_paper": bool(np.allclose(result.best.to_vector(), load_gains("paper").to_vector(), rtol=1e-9, atol=0)),
        "rows": rows,
    }


def first_run_seconds() -> float:
    """Wall time of one paper learning in a fresh process with an empty kernel cache (compile included)."""
    with tempfile.TemporaryDirectory() as cache, tempfile.TemporaryDirectory() as out:
        env = dict(os.environ, BIPED_CACHE_DIR=cache)
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "biped", "learn", "--no-render", "--quiet", "--out", out],
                       check=True, env=env, capture_output=True)  # fmt: skip
        return time.perf_counter() - t0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--no-first-run", action="store_true")
    add_json_out(parser)
    args = parser.parse_args()
    import biped  # noqa: F401  (warm the kernel cache before timing)

    walls: dict[str, list[float]] = {"sequential": [], "ahead": []}
    reference, same, shipped, ahead_counts = None, True, True, None
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(args.rounds):
            for mode in ("sequential", "ahead"):
                folder = Path(tmp) / f"{mode}-{k}"
                folder.mkdir()
                run = learn_once(folder, ahead=mode == "ahead", workers=args.workers)
                walls[mode].append(run["wall_s"])
                shipped &= run["matches_shipped_paper"]
                reference = reference or run["rows"]
                same &= run["rows"] == reference
                if mode == "ahead":
                    ahead_counts = run["ahead"]
    ratios = [s / a for s, a in zip(walls["sequential"], walls["ahead"])]
    out = {
        "workers": args.workers,
        "cpu_count": os.cpu_count(),
        "wall_s": {mode: [round(w, 2) for w in ws] for mode, ws in walls.items()},
        "median_wall_s": {mode: round(statistics.median(ws), 2) for mode, ws in walls.items()},
        "speedup_sequential_over_ahead": [round(r, 3) for r in ratios],
        "evaluated_ahead_and_used": ahead_counts,
        "every_run_ends_in_the_shipped_paper_gains": shipped,
        "journals_identical": same,
    }
    if not args.no_first_run:
        out["first_run_with_compile_s"] = round(first_run_seconds(), 2)
    emit(out, args.json_out)


if __name__ == "__main__":
    main()
