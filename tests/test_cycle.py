"""biped analyze (biped/experiments/cycle.py): the walk's limit cycle."""

import json
import math

import numpy as np
import pytest

from _cli import assert_one_line_error, run_main
from _images import assert_drawn, png_pixels
from biped.errors import BipedError
from biped.sim.simulate import simulate
from biped.experiments import cycle as lc
from biped.sim import section as sec

pytestmark = pytest.mark.slow  # every test here runs the CLI or a learning run end to end


@pytest.fixture(scope="module")
def walker_8s():
    return lc.analyze("walker", duration=8.0)


def test_analyze_a_short_walker_walk(walker_8s):
    a = walker_8s
    assert isinstance(a.converged, bool) and a.reason
    assert len(a.distances) == len(a.step_periods_s) == a.steps
    assert a.max_floquet is not None and math.isfinite(a.max_floquet)
    assert all(np.isfinite(v) for v in a.floquet_multipliers) and all(np.isfinite(v) for v in a.local_multipliers)
    assert a.max_floquet == pytest.approx(max(abs(v) for v in a.floquet_multipliers))
    assert a.stable == (a.max_floquet < 1)
    assert set(a.fixed_point) == set(sec.COORDINATES)
    assert 0.2 < a.cycle_mean(a.step_lengths_m) < 0.5 and 0.4 < a.cycle_mean(a.step_periods_s) < 1.0
    assert 0.3 < a.speed_mps < 0.8 and a.cost_of_transport > 0
    out = a.to_dict()
    text = json.dumps(out, allow_nan=False)
    for key in ("max_floquet", "converged_step", "floquet_multipliers", "fixed_point", "stable", "steps",
                "step_length_m", "step_period_s"):  # fmt: skip
        assert key in out
    assert all(len(pair) == 2 for pair in out["floquet_multipliers"]) and text
    assert "jitters" in a.reason or "stays within" in a.reason


def test_analyze_a_falling_gait_reports_why(tmp_path):
    a = lc.analyze("p0", duration=5.5)
    assert not a.converged and a.converged_step is None and "fell at 1.56 s" in a.reason
    assert a.max_floquet is None and a.floquet_multipliers == [] and not a.stable
    json.dumps(a.to_dict(), allow_nan=False)
    paths = lc.write_analysis(a, tmp_path)
    assert all(p.exists() for p in paths)


def test_analyze_too_short_a_walk_and_bad_arguments():
    a = lc.analyze("walker", duration=2.0)
    assert not a.converged and "only" in a.reason and a.max_floquet is None
    with pytest.raises(BipedError, match="duration"):
        lc.analyze("walker", duration=0)
    with pytest.raises(BipedError, match="no gains named"):
        lc.analyze("nope")


@pytest.mark.parametrize("sim", ["robust", {}])
def test_analyze_refuses_a_sim_that_is_not_a_sim_config(sim):
    """'robust' was an AttributeError ('str' object has no attribute 'robot'); {} was taken as not given."""
    with pytest.raises(BipedError, match=r"analyze's sim must be a SimConfig \(SimConfig.for_gains\(gains\)\) or None, got "):
        lc.analyze("walker", sim=sim)


def test_format_analysis_is_readable(walker_8s):
    text = lc.format_analysis(walker_8s, title="t")
    assert "max |lambda|" in text and "Floquet multipliers" in text and "cost of transport" in text


# --- the command line -------------------------------------------------------------------


def test_cli_analyze_json_and_files(tmp_path, capfd):
    proc = run_main(capfd, "analyze", "--gains", "walker", "--duration", "8", "--json", "--out", tmp_path / "a")
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert {"max_floquet", "converged_step", "floquet_multipliers", "fixed_point", "stable", "steps"} <= set(out)
    assert json.loads((tmp_path / "a" / lc.ANALYSIS_NAME).read_text())["max_floquet"] == out["max_floquet"]
    for name in lc.FIGURE_NAMES:
        assert_drawn(png_pixels(tmp_path / "a" / name))  # decoded whole, and drawn on


@pytest.mark.parametrize(
    "args, fragment",
    [
        (("--gains", "nope"), "no gains named 'nope'"),
        (("--duration", "-3"), "--duration must be > 0"),
        (("--duration", "0"), "--duration must be > 0"),
        (("--duration", "nan"), "must be finite"),
        (("--config", "missing.toml"), "does not exist"),
    ],
)
def test_cli_analyze_bad_input_is_one_line(args, fragment, tmp_path, capfd):
    assert_one_line_error(run_main(capfd, "analyze", *args, cwd=tmp_path), fragment)


def test_local_jacobian_has_zero_columns_for_the_forgotten_controller_memory():
    traj = simulate("walker", duration=4.0, record="fitness")
    res = lc.local_floquet("walker", traj.exchange_states[3], horizon=3.0)
    names = sec.COORDINATES
    for name in ("support_force", "swing_force", "swing_ankle_integral"):
        assert abs(res.jacobian[:, names.index(name)]).max() < 1e-9, name
    assert abs(res.multipliers[-1]) < 1e-9 and res.failed == ()


def test_cycle_energy_is_eq9_and_may_end_on_the_last_tick():
    traj = simulate("walker", duration=2.0)
    t_last = float(traj.time[-1])
    columns = [lc.QPOS_NAMES.index(name) for name in lc.TORQUE_NAMES]
    by_hand = float(np.abs(traj.torque[:-1] * np.diff(traj.qpos[:, columns], axis=0)).sum())
    # a cycle that ends after the last recorded state stops at it
    assert lc._energy(traj, 0.0, t_last + 1.0) == pytest.approx(by_hand, rel=1e-12)
    assert lc._energy(traj, 0.0, t_last) == pytest.approx(by_hand, rel=1e-12)
    i0, i1 = np.searchsorted(traj.time, [0.5 - 1e-9, 1.0 - 1e-9])
    window = float(np.abs(traj.torque[i0:i1] * np.diff(traj.qpos[i0 : i1 + 1, columns], axis=0)).sum())
    assert lc._energy(traj, 0.5, 1.0) == pytest.approx(window, rel=1e-12) and 0 < window < by_hand
    assert lc._energy(traj, 0.5, 0.5) == 0.0


@pytest.mark.parametrize("kwargs, message", [
    (dict(fd_points="x"), "fd_points must be an integer"), (dict(fd_points=True), "fd_points must be an integer"),
    (dict(seed=None), "seed must be an integer"), (dict(seed=-1), "seed must be an integer"),
    (dict(local="no"), "local must be True or False"), (dict(local=None), "local must be True or False"),
])
def test_analyze_refuses_its_finite_difference_arguments_before_the_walk(kwargs, message):
    # read only once a walk converged: fd_points="x" and local="no" were taken for a walk that did not (hostile api3)
    with pytest.raises(BipedError, match=message):
        lc.analyze("walker", duration=1.0, **kwargs)


@pytest.mark.parametrize("per_step", [np.float64(0.5), None, "abc", {}])
def test_cycle_mean_of_no_per_step_list_is_one_line(per_step):
    # a NumPy scalar was an IndexError (hostile api3, s14)
    analysis = lc.CycleAnalysis(converged=False, converged_step=None, reason="", summary={}, tolerance=1.0,
                                step_lengths_m=[], step_periods_s=[])
    with pytest.raises(BipedError, match="cycle_mean takes a per-step list"):
        analysis.cycle_mean(per_step)
