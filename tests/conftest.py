import os

os.environ.setdefault("MPLBACKEND", "Agg")
os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")

import pytest


@pytest.fixture
def simulations(monkeypatch):
    """Counts the episodes the objective simulates in this process (with the serial executor)."""
    import biped.evaluate.objective as objective_module

    count = {"n": 0}
    real = objective_module.simulate

    def counting(*args, **kwargs):
        count["n"] += 1
        return real(*args, **kwargs)

    monkeypatch.setattr(objective_module, "simulate", counting)
    return count


@pytest.fixture
def saved_figures(monkeypatch):
    """Every matplotlib Figure saved in this process during the test, in order, artists and all.

    A figure test can then check what was drawn (the bars' heights, the
    curves' data), not only that a PNG was written.
    """
    from matplotlib.figure import Figure

    saved = []
    real = Figure.savefig

    def keeping(self, *args, **kwargs):
        saved.append(self)
        return real(self, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", keeping)
    return saved
