"""Hostile but realistic input to ``biped walk`` and ``biped model``, as a user types it.

Every case runs the real command line in a subprocess and checks what the
user sees: exit code 0 with honest output, or exit code 2 with one line on
stderr that names the value and the fix, never a traceback or a hang.
"""

from __future__ import annotations

import json
import math

import pytest

from _cli import assert_one_line_error, run_cli
from biped.control.gains import load_gains


def _strict_json(text: str):
    """json.loads that refuses NaN and Infinity, as any other JSON reader would."""

    def refuse(constant):
        raise ValueError(f"{constant} is not JSON")

    return json.loads(text, parse_constant=refuse)


@pytest.fixture()
def nan_torque_gains(tmp_path):
    """p0 with a setpoint near the float range: eq. (5) computes inf - inf at t = 0."""
    path = tmp_path / "nan_torque.json"
    path.write_text(json.dumps(load_gains("p0").replace(theta_sp3=1e308, ki3=-1e3).to_dict()))
    return path


# --- divergence is a fall, always finite -------------------------------------------------


def test_walk_json_of_a_diverging_walk_is_finite_json(nan_torque_gains):
    proc = run_cli("walk", "--gains", nan_torque_gains, "--json")
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""
    summary = _strict_json(proc.stdout)
    assert summary["fell"] and summary["fall_reason"] == "diverged"
    assert all(math.isfinite(summary[k]) for k in ("distance_m", "balance_time_s", "energy_J", "mean_speed_mps"))


def test_walk_out_of_a_diverging_walk_writes_everything(nan_torque_gains, tmp_path):
    out = tmp_path / "walk"
    proc = run_cli("walk", "--gains", nan_torque_gains, "--out", out, "--no-animation")
    assert proc.returncode == 0, proc.stderr
    assert "fell at 0.000 s (diverged)" in proc.stdout
    assert _strict_json((out / "summary.json").read_text())["fall_reason"] == "diverged"
    assert (out / "trajectory.npz").stat().st_size > 0 and (out / "filmstrip.png").stat().st_size > 0
