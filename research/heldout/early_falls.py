"""What the samples that fell before their push had: means and a logistic fit of the early falls.

    python research/heldout/early_falls.py SAMPLED.json

SAMPLED.json is a ``biped robustness --sample N --json``.  Prints the mean of every drawn value over the samples
that fell before their push could be placed (``push_placed`` false) and over the others, and the coefficients of a
logistic regression (Newton's method) of "fell before the push" on the drawn values (log-odds per unit).
"""

from __future__ import annotations

import json
import sys

import numpy as np

COLUMNS = (("rough", 100.0, "per cm of H"), ("start_speed", 1.0, "per m/s"), ("slope", 1.0, "per degree uphill"),
           ("torso_mass", 0.1, "per 10 % torso mass"), ("mass", 0.1, "per 10 % every link"),
           ("friction", 1.0, "per unit friction"), ("motor_strength", 0.1, "per 10 % motor strength"))  # fmt: skip


def logistic(x: np.ndarray, y: np.ndarray, iterations: int = 50) -> np.ndarray:
    w = np.zeros(x.shape[1])
    for _ in range(iterations):
        p = 1.0 / (1.0 + np.exp(-x @ w))
        w -= np.linalg.solve(-(x.T * (p * (1 - p))) @ x, x.T @ (y - p))
    return w


def main(argv: list[str]) -> int:
    samples = json.load(open(argv[0]))["samples"]
    early = np.array([not s["push_placed"] for s in samples], float)
    out = {"samples": len(samples), "fell_before_push": int(early.sum()), "means": {}, "logit": {}}
    for key, scale, _ in COLUMNS:
        v = np.array([s[key] for s in samples])
        out["means"][key] = {"early": float(v[early == 1].mean()), "others": float(v[early == 0].mean())}
    x = np.column_stack([np.ones(len(samples))] + [np.array([s[k] for s in samples]) * sc for k, sc, _ in COLUMNS]
                        + [np.abs(np.array([s["start_speed"] for s in samples]) - 0.75)])  # fmt: skip
    w = logistic(x, early)
    out["logit"] = {"intercept": float(w[0]), **{u: float(c) for (_, _, u), c in zip(COLUMNS, w[1:])},
                    "per m/s of start speed away from 0.75": float(w[-1])}  # fmt: skip
    print(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
