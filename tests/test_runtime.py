"""The episode runtime (biped/sim/runtime.py): sub-steps, the world's gravity, its cache, pushes and the clock."""

from __future__ import annotations

import pytest

from biped.control.config import ControllerConfig
from biped.errors import BipedError
from biped.robot.spec import RobotSpec
from biped.sim.runtime import control_substeps


@pytest.mark.parametrize("period, substeps", [(0.003, 3), (0.001, 1), (0.01, 10)])
def test_a_control_tick_is_a_whole_number_of_physics_steps(period, substeps):
    assert control_substeps(ControllerConfig(control_period=period), RobotSpec()) == substeps  # 1 ms steps


@pytest.mark.parametrize("period", [0.0025, 0.0004, 0.0031])
def test_a_control_period_between_whole_steps_is_refused_naming_both(period):
    with pytest.raises(BipedError, match=rf"^the control period \({period} s\) must be a whole number of physics "
                                         r"timesteps \(0\.001 s\)$"):
        control_substeps(ControllerConfig(control_period=period), RobotSpec())


def _runtime(**kwargs):
    from biped.sim.runtime import EpisodeRuntime

    return EpisodeRuntime(RobotSpec(), ControllerConfig(), **kwargs)


def test_runtimes_share_this_threads_world_unless_asked_not_to():
    """shared (the default, what an evaluation wants): the next episode of the same robot and ground reuses the
    model and data; shared=False (a viewer, an environment) builds its own."""
    first = _runtime(slope_deg=1.25)
    assert _runtime(slope_deg=1.25).model is first.model and _runtime(slope_deg=1.25).data is first.data
    own = _runtime(slope_deg=1.25, shared=False)
    assert own.model is not first.model and own.data is not first.data


def test_the_world_cache_keeps_the_eight_last_used():
    slopes = [2.0 + 0.125 * i for i in range(9)]  # nine grounds no other test uses
    models = {s: _runtime(slope_deg=s).model for s in slopes[:8]}
    assert _runtime(slope_deg=slopes[0]).model is models[slopes[0]]  # reused: now the last used
    _runtime(slope_deg=slopes[8])  # the ninth: the least recently used (slopes[1]) goes
    assert _runtime(slope_deg=slopes[0]).model is models[slopes[0]]
    assert _runtime(slope_deg=slopes[1]).model is not models[slopes[1]]


def test_a_push_is_its_impulse_over_one_tick_and_pushes_in_one_tick_add():
    world = _runtime(shared=False)
    world.reset()
    tick = world.schedule_push(0.5, 1.2)  # 1.2 N s at 0.5 s: tick 166 of 3 ms
    assert tick == 166 and world.push_force(tick) == pytest.approx(400.0)  # 1.2 N s / 3 ms
    world.schedule_push(0.4995, -0.3)
    assert world.pushes == {166: pytest.approx(300.0)}
    assert world.push_force(tick + 1) == 0.0 and world.push_force(0) == 0.0  # no push: no force
    world.reset()
    assert world.pushes == {}


def test_mujocos_reset_is_seen_as_a_clock_behind_the_ticks_stepped():
    world = _runtime(shared=False)
    world.reset()
    for tick in range(10):
        world.step(tick)
    assert world.time == pytest.approx(0.03)
    assert world.reset_by_mujoco(10) is False  # on time
    assert world.reset_by_mujoco(11) is True  # a tick behind: MuJoCo put its clock back
    world.data.time = 0.0  # what mj_resetData after a bad state does
    assert world.reset_by_mujoco(10) is True and world.reset_by_mujoco(0) is False
