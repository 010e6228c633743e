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
