"""Test objectives for the optimiser tests (tests/test_methods.py, tests/test_optuna.py)."""

from __future__ import annotations

import numpy as np


class Recorder:
    """An objective plus an fmap that remember how they were called."""

    def __init__(self, fun):
        self.fun = fun
        self.points: list[bytes] = []
        self.batches: list[int] = []

    def __call__(self, x):
        self.points.append(np.asarray(x, dtype=float).tobytes())
        return self.fun(x)

    def fmap(self, xs):
        self.batches.append(len(xs))
        return [self(x) for x in xs]
