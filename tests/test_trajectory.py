"""The trajectory record (biped/sim/trajectory.py): what it says of itself, and which files it reads back."""

import numpy as np
import pytest

from biped.errors import BipedError
from biped.sim.simulate import simulate
from biped.sim.trajectory import Trajectory


@pytest.fixture(scope="module")
def walks():
    return simulate("walker", duration=0.5), simulate("walker", duration=0.5, record="fitness")


def test_a_full_record_is_full_and_a_fitness_only_one_is_not(walks):
    full, fitness_only = walks
    assert full.is_full is True and full.qpos is not None
    assert fitness_only.is_full is False and fitness_only.qpos is None


def test_the_repr_leaves_the_exchange_and_final_states_out(walks):
    """They are MuJoCo states (every qpos, qvel and the controller's memory at each exchange): the record's repr
    would be pages long; the fields are there all the same."""
    full, _ = walks
    assert full.exchange_states and full.final_state is not None
    text = repr(full)
    assert "exchange_states" not in text and "final_state" not in text and "summary=" in text


@pytest.mark.parametrize("keep", ["summary", "info"])
def test_a_file_with_a_summary_or_an_info_but_not_both_is_no_trajectory(tmp_path, walks, keep):
    full, _ = walks
    path = tmp_path / "t.npz"
    full.save(path)
    with np.load(path) as files:
        arrays = {name: files[name] for name in files.files if name in ("time", "qpos", keep)}
    np.savez(tmp_path / "half.npz", **arrays)
    with pytest.raises(BipedError, match=r"half.npz is not a trajectory written by biped \(it has no summary or info\)"):
        Trajectory.load(tmp_path / "half.npz")
    back = Trajectory.load(path)  # both: read back
    assert back.summary == full.summary and np.array_equal(back.qpos, full.qpos)
