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
