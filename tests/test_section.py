"""The walk's Poincaré section (biped/sim/section.py)."""


import numpy as np

from biped.control.gains import load_gains
from biped.sim.config import SimConfig
from biped.sim.simulate import simulate
from biped.sim import section as sec


def test_section_point_round_trip_and_the_one_step_map():
    traj = simulate("walker", duration=3.0, record="fitness")
    states = traj.exchange_states
    for state in states[1:3]:  # one of each support
        rebuilt = sec.state_at(sec.section_point(state), state)
        assert np.array_equal(rebuilt.qpos, state.qpos) and np.array_equal(rebuilt.qvel, state.qvel)
        assert rebuilt.controller == state.controller
    assert {s.controller.state.support for s in states[1:3]} == {"right", "left"}
    # the one-step map from a rebuilt state gives the walk's next section point
    step = sec.StepMap(load_gains("walker"), states[1], SimConfig(), 3.0)
    np.testing.assert_allclose(step(sec.section_point(states[1]) / sec.SCALE) * sec.SCALE, sec.section_point(states[2]),
                               rtol=1e-9, atol=1e-9)  # fmt: skip  (z is in SCALE units: rounding only)


def test_section_points_are_mirrored_support_and_swing():
    traj = simulate("walker", duration=3.0, record="fitness")
    a, b = traj.exchange_states[2], traj.exchange_states[3]
    pa, pb = sec.section_point(a), sec.section_point(b)
    names = sec.COORDINATES
    # just after an exchange the new support leg's hip is flexed forward and the swing leg's extended
    assert pa[names.index("support_hip")] > pa[names.index("swing_hip")]
    assert pb[names.index("support_hip")] > pb[names.index("swing_hip")]
    assert len(names) == 22 and names[:17] == tuple(sec.SECTION_NAMES)


def test_a_section_point_above_a_raised_floor_and_its_state_and_back():
    """hip_z is the hip's height above the floor under the support ankle: 2 cm of floor add 2 cm to qpos z."""
    state = simulate("walker", duration=2.0, record="fitness").exchange_states[1]
    point = sec.section_point(state)
    raised = sec.state_at(point, state, ground=0.02)
    assert raised.qpos[1] == state.qpos[1] + 0.02 and np.array_equal(raised.qpos[2:], state.qpos[2:])  # z, then pitch and joints
    np.testing.assert_array_equal(sec.section_point(raised, ground=0.02), point)
    # a step-map schedule: the ticks at which a leg changes mode, and the length, by hand
    from types import SimpleNamespace

    modes = np.zeros((6, 2), dtype=np.int8)
    modes[2:, 0], modes[4:, 1] = 1, 2  # the right leg changes at tick 2, the left at tick 4
    assert sec.schedule(SimpleNamespace(leg_mode=modes, time=np.arange(6) * 0.003)) == (6, (1, 3))


def test_the_config_modulators_start_phase_is_a_fresh_walks_only():
    from biped.control.config import ControllerConfig
    from biped.robot.spec import RobotSpec

    config = ControllerConfig(start_phase="speed")
    assert sec.config_modulators(config, RobotSpec()).start_phase is not None  # a walk from the initial condition
    assert sec.config_modulators(config, RobotSpec(), fresh_start=False).start_phase is None  # from a saved state


def test_the_step_map_is_none_for_a_step_not_taken_or_taken_on_other_ticks():
    states = simulate("walker", duration=3.0, record="fitness").exchange_states
    z = sec.section_point(states[1]) / sec.SCALE
    assert sec.StepMap(load_gains("walker"), states[1], SimConfig(), 0.05)(z) is None  # no exchange within 0.05 s
    recorded = sec.StepMap(load_gains("walker"), states[1], SimConfig(), 3.0, schedule=(0, ()))  # records leg modes
    ticks = sec.schedule(recorded.run(z))
    assert sec.StepMap(load_gains("walker"), states[1], SimConfig(), 3.0, schedule=ticks)(z) is not None
    assert sec.StepMap(load_gains("walker"), states[1], SimConfig(), 3.0, schedule=(ticks[0] + 1, ticks[1]))(z) is None


def test_each_coordinates_scale_is_the_unit_its_doc_gives():
    """SCALE (z = point / SCALE in the step map): 0.01 m for heights, 0.05 rad for angles, 0.1 m/s for speeds,
    0.5 rad/s for angular rates, 10 N for the filtered forces, 0.01 rad s for the role integrals."""
    unit = {"hip_z": 0.01, "pitch": 0.05, "hip_vx": 0.1, "hip_vz": 0.1, "pitch_rate": 0.5,
            "support_force": 10.0, "swing_force": 10.0}  # fmt: skip
    for name in sec.COORDINATES:
        if name not in unit:
            unit[name] = 0.01 if name.endswith("_integral") else 0.5 if name.endswith("_rate") else 0.05
    assert sec.SCALE.tolist() == [unit[name] for name in sec.COORDINATES]
    assert sec.SECTION_SCALE.tolist() == sec.SCALE[: sec.N_MECHANICAL].tolist()


def test_a_step_map_is_read_only():
    """A StepMap is one fixed map (the Floquet analysis evaluates it many times): its fields are not reassigned."""
    import dataclasses

    import pytest

    step = sec.StepMap(load_gains("walker"), None, SimConfig(), 3.0)  # no state is needed to build one
    with pytest.raises(dataclasses.FrozenInstanceError):
        step.horizon = 0.05
