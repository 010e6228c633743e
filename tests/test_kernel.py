"""The compiled episode kernel against the same code run as plain Python."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from biped import _jit
from biped.sim.simulate import simulate

CASES = {
    "walker": dict(gains="walker"),
    "p0": dict(gains="p0"),
    "pushed-uphill": dict(gains="walker", push=(1.2, -4.0), slope_deg=3.0),
}

_SCRIPT = """
import json, sys
import numpy as np
from biped.sim.simulate import simulate
cases = json.loads(sys.argv[1])
out = {}
for name, kw in cases.items():
    if kw.get("push"):
        kw["push"] = tuple(kw["push"])
    t = simulate(kw.pop("gains"), **kw)
    out[name + "/qpos"] = t.qpos
    out[name + "/torque"] = t.torque
    out[name + "/leg_mode"] = t.leg_mode
np.savez(sys.argv[2], **out)
"""


@pytest.mark.slow
@pytest.mark.skipif(not _jit.HAVE_NUMBA, reason="numba is not installed: everything already runs as plain Python")
def test_compiled_and_plain_python_give_bit_identical_episodes(tmp_path):
    path = tmp_path / "plain.npz"
    env = dict(os.environ, BIPED_NO_JIT="1")
    cases = {k: {**v, "push": list(v["push"]) if "push" in v else None} for k, v in CASES.items()}
    subprocess.run([sys.executable, "-c", _SCRIPT, json.dumps(cases), str(path)], check=True, env=env, timeout=300)
    plain = np.load(path)
    for name, kwargs in CASES.items():
        kwargs = dict(kwargs)
        traj = simulate(kwargs.pop("gains"), **kwargs)
        for field in ("qpos", "torque", "leg_mode"):
            assert np.array_equal(getattr(traj, field), plain[f"{name}/{field}"]), (name, field)


def test_kernel_cache_folder_follows_the_sources(tmp_path, monkeypatch):
    if not _jit.HAVE_NUMBA:
        pytest.skip("numba is not installed")
    monkeypatch.setenv("BIPED_CACHE_DIR", str(tmp_path))
    folder = _jit.cache_dir()
    assert folder.parent == tmp_path and folder.name.startswith("numba-")
    assert _jit.cache_dir() == folder  # the same sources, the same folder
    monkeypatch.setenv("BIPED_CACHE_DIR", "/proc/no-such-place")
    assert _jit.cache_dir() is None  # not writable: compile without a disk cache


def test_controller_object_and_kernel_agree():
    """The Controller class, fed the measurements of a simulated walk, gives its torques."""
    from biped.control.controller import Controller
    from biped.control.gains import load_gains
    from biped.robot.mjcf import build_model
    from biped.robot.physics import Physics
    from biped.robot.spec import RobotSpec
    import mujoco

    traj = simulate("walker", duration=2.0)
    spec = RobotSpec()
    model = build_model(spec)
    data = mujoco.MjData(model)
    physics = Physics(model, data, spec)
    controller = Controller(load_gains("walker"))
    for i in range(len(traj.time)):
        data.qpos[:], data.qvel[:] = traj.qpos[i], traj.qvel[i]
        data.sensordata[:] = traj.contact_force[i]
        torques = controller.step(physics.measure())
        assert np.array_equal(torques, traj.torque[i]), i
