"""Golden walks: the shipped gain sets on the default robot, to 1e-9, field by field.

A change in the controller or the physics (a reset dropped, a constant
changed, a tick lost) moves these numbers even where every range test still
passes; this test names the gain set, the duration and the field that moved.

Tolerance: 1e-9 relative.  The episode is deterministic: the team measured
bit-identical summaries on one machine and differences of about 1e-11
across machines (other CPUs and BLAS builds round MuJoCo's solver
differently), so 1e-9 is a hundred times that, and far below any change a
code edit makes (dropping the swing-ankle integral's reset changes p0's
walk from 4 steps to 5).

To accept a change on purpose: python tests/golden/regenerate.py.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).with_name("golden")))
import regenerate  # noqa: E402  (tests/golden/regenerate.py)

from biped.sim.simulate import simulate  # noqa: E402

GOLDEN = json.loads(regenerate.PATH.read_text())["summaries"]
RTOL = 1e-9
CASES = [(name, duration) for name in GOLDEN for duration in GOLDEN[name]]


def test_every_shipped_gain_set_and_duration_is_pinned():
    from biped.control.gains import named_sets

    assert sorted(GOLDEN) == sorted(named_sets())
    assert all(sorted(GOLDEN[name]) == sorted(f"{d:g}" for d in regenerate.DURATIONS) for name in GOLDEN)


@pytest.mark.parametrize("name, duration", CASES, ids=[f"{n}-{d}s" for n, d in CASES])
def test_walk_matches_its_golden_summary(name, duration):
    summary = simulate(name, duration=float(duration)).summary
    moved = []
    for field, want in GOLDEN[name][duration].items():
        got = summary[field]
        same = math.isclose(got, want, rel_tol=RTOL, abs_tol=0.0) if isinstance(want, float) else got == want
        if not same:
            moved.append(f"{field}: golden {want!r}, now {got!r}")
    assert not moved, f"walk --gains {name} --duration {duration}: " + "; ".join(moved)
