"""MuJoCo's warnings go to whoever collects them: never to MUJOCO_LOG.TXT."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import mujoco
import pytest

from biped.robot.mjcf import build_model
from biped.robot.mujoco_messages import collect_warnings


def _warn_once() -> None:
    """Makes MuJoCo warn: a velocity beyond its mjMAXVAL (1e10) at the next step."""
    model = build_model()
    data = mujoco.MjData(model)
    data.qvel[3] = 1e20
    mujoco.mj_step(model, data)


def test_warnings_are_collected_and_nest():
    with collect_warnings() as outer:
        with collect_warnings() as inner:
            _warn_once()
        assert len(inner) == 1 and "Nan, Inf or huge value in QVEL at DOF 3" in inner[0]
        _warn_once()
    assert len(outer) == 2  # its own, and the inner collection's


@pytest.mark.slow
def test_outside_a_collection_a_warning_goes_to_stderr_and_no_file_is_written(tmp_path):
    script = textwrap.dedent("""
        import mujoco
        from biped.robot.mjcf import build_model  # biped collects while compiling: its handler is in
        model = build_model()
        data = mujoco.MjData(model)
        data.qvel[3] = 1e20
        mujoco.mj_step(model, data)  # the user's own step, not collected
    """)
    proc = subprocess.run([sys.executable, "-c", script], cwd=tmp_path, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr.startswith("MuJoCo warning: Nan, Inf or huge value in QVEL at DOF 3")
    assert list(tmp_path.iterdir()) == []  # no MUJOCO_LOG.TXT


@pytest.mark.parametrize("setting", ["shank_inertia = 1e308", "thigh_inertia = 1e308"])
def test_a_robot_mujoco_cannot_integrate_warns_into_the_walk_not_the_terminal(tmp_path, capfd, setting):
    """The energy audit's forward pass after the episode warned outside the episode's collection: one
    'MuJoCo warning:' line on stderr above biped's own error (hostile probe, 2026-12-21)."""
    from _cli import assert_one_line_error, run_main

    config = tmp_path / "robot.toml"
    config.write_text(f"[robot]\n{setting}\n")
    assert_one_line_error(run_main(capfd, "walk", "--duration", "0.3", "--json", "--config", config),
                          "biped walk: error: the simulation diverged")  # fmt: skip
    from biped import load_gains, simulate
    from biped.robot.spec import RobotSpec

    name, value = setting.split(" = ")
    traj = simulate(load_gains("p0"), duration=0.3, spec=RobotSpec(**{name: float(value)}))
    assert traj.info["mujoco_warnings"] and traj.summary["fall_reason"] == "diverged"
