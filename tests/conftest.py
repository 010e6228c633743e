import os

os.environ.setdefault("MPLBACKEND", "Agg")
os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")

import pytest

#: Markers that make a test slow by their nature: a browser or a Ray cluster takes seconds to start.
_SLOW_BY_NATURE = ("browser", "ray")


def pytest_collection_modifyitems(config, items):
    """Browser and Ray tests are also ``slow``, so ``pytest -m "not slow"`` (the fast lane) leaves them out.

    Under pytest-xdist (``-n 2 --dist loadgroup`` in pyproject.toml) the browser tests share one worker,
    and so do the Ray tests: a browser test's software WebGL takes a core and its waits were sized for one
    browser at a time, and two local Ray clusters would contend for the same ports.
    """
    for item in items:
        natures = [name for name in _SLOW_BY_NATURE if item.get_closest_marker(name)]
        if natures and not item.get_closest_marker("slow"):
            item.add_marker(pytest.mark.slow)
        if natures:
            item.add_marker(pytest.mark.xdist_group(natures[0]))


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


@pytest.fixture()
def nan_torque_gains(tmp_path):
    """p0 with a setpoint near the float range: eq. (5) computes inf - inf at t = 0 (a walk that diverges)."""
    import json

    from biped.control.gains import load_gains

    path = tmp_path / "nan_torque.json"
    path.write_text(json.dumps(load_gains("p0").replace(theta_sp3=1e308, ki3=-1e3).to_dict()))
    return path
