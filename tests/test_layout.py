"""The declared array layouts (biped/control/layout.py) and the compiled kernel's cache key (biped/_jit.py)."""

from pathlib import Path

import numpy as np
import pytest

import biped._jit as jit
from biped.control import layout
from biped.control.controller import Controller, controller_params, measurement_vector
from biped.control.gains import NAMES, load_gains
from biped.control.config import ControllerConfig
from biped.robot.mjcf import build_model
from biped.robot.physics import LegState, Physics, leg_values
from biped.robot.spec import RobotSpec
from biped.sim import kernel


@pytest.mark.parametrize(
    "lay, size",
    [(layout.LEG, 10), (layout.MEASUREMENT, 23), (layout.STATE, 11), (layout.PARAMS, 63), (layout.RECORD, 36),
     (layout.GEOMETRY, 14)],
)  # fmt: skip
def test_every_layout_is_contiguous_and_unique(lay, size):
    assert len(lay) == lay.size == size
    covered = np.zeros(lay.size, dtype=int)
    for name in lay.names:
        covered[lay.slice(name)] += 1
        assert lay.slice(name).start == getattr(lay.at, name)
    assert np.all(covered == 1)  # every element belongs to exactly one field


def test_the_parameters_start_with_the_gains_in_table_ii_order():
    assert layout.PARAMS.names[: len(NAMES)] == NAMES
    p = controller_params(load_gains("walker"), ControllerConfig(), RobotSpec())
    assert [p[getattr(layout.PARAMS.at, n)] for n in NAMES] == load_gains("walker").to_vector().tolist()
    assert p[layout.PARAMS.at.dt] == 0.003 and p[layout.PARAMS.at.ankle_damping] == RobotSpec().ankle_damping


def test_a_layout_refuses_a_name_twice():
    with pytest.raises(ValueError, match="twice"):
        layout.Layout("Bad", ["a", ("a", 2)])


def test_the_kernels_measurement_is_the_controllers_by_name():
    """The kernel copies leg_values' LegState fields into the leg blocks; the Controller fills them by name."""
    spec = RobotSpec()
    model = build_model(spec)
    import mujoco

    data = mujoco.MjData(model)
    rng = np.random.default_rng(3)
    data.qpos[:] = rng.normal(scale=0.3, size=model.nq)
    data.qvel[:] = rng.normal(size=model.nv)
    data.sensordata[:] = rng.uniform(0, 50, size=model.nsensordata)
    physics = Physics(model, data, spec)
    m = physics.measure()
    expected = measurement_vector(m)
    # the kernel's copy, done as the kernel does it
    vec = np.zeros(layout.MEASUREMENT.size)
    for base, side in ((layout.MEASUREMENT.at.right, "right"), (layout.MEASUREMENT.at.left, "left")):
        v = leg_values(data.qpos, data.qvel, data.sensordata, *physics.leg_indices(side), data.qpos[0], data.qpos[1],
                       data.qpos[2], data.qvel[2], spec.thigh_length, spec.shank_length, 0.0)  # fmt: skip
        assert LegState(*v) == m.leg_state(side)
        vec[base : base + layout.LEG.size] = [v[k] for k in layout.LEG_FROM_STATE]
    vec[layout.MEASUREMENT.at.torso_rate] = data.qvel[2]  # the kernel's torso rate: qvel of the root's pitch
    np.testing.assert_array_equal(vec[2:], np.array(expected)[2:])
    assert [getattr(m.right, f) for f in layout.LEG_FIELDS] == expected[layout.MEASUREMENT.slice("right")]


def test_the_compiled_kernels_cache_is_keyed_by_every_module_it_reaches():
    files = {str(Path(f).relative_to(Path(jit.__file__).parent)) for f in jit.sources("biped.sim.kernel")}
    assert {"_jit.py", "sim/kernel.py", "control/tick.py", "control/laws.py", "control/events.py", "control/fsm.py",
            "control/layout.py", "control/gains.py", "robot/physics.py"} <= files  # fmt: skip
    assert not any(f.startswith(("experiments/", "optimize/", "evaluate/", "viz/", "cli")) for f in files)


def test_editing_a_reached_source_changes_the_cache_folder(tmp_path, monkeypatch):
    monkeypatch.setenv("BIPED_CACHE_DIR", str(tmp_path))
    before = jit.cache_dir("biped.sim.kernel")
    laws = Path(jit.__file__).parent / "control" / "laws.py"
    original = laws.read_bytes()
    real_read = Path.read_bytes
    monkeypatch.setattr(Path, "read_bytes", lambda self: original + b"\n# edited\n" if self == laws else real_read(self))
    after = jit.cache_dir("biped.sim.kernel")
    assert before is not None and after is not None and before != after


def test_the_controller_and_kernel_memory_share_the_state_layout():
    controller = Controller(load_gains("p0"))
    assert len(controller.memory) == layout.STATE.size
    assert controller.memory[layout.STATE.at.force_right] == controller.filtered_force["right"]
    assert kernel.S == layout.STATE.at and kernel.R == layout.RECORD.at
