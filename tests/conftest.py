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
