"""biped.sim.initial: the initial condition's checks (the posture itself is tested through test_simulate)."""

import re

import pytest

from biped.errors import BipedError
from biped.sim.initial import MAX_START_SPEED, InitialCondition


@pytest.mark.parametrize("speed", [1e6, -1e6, 5.01, -6.0, 1e308])
def test_a_start_speed_beyond_5_m_s_is_refused_naming_it(speed):
    # 1e6 m/s "walked": diverged at the first tick, summarised as a fall like any other
    with pytest.raises(BipedError, match=r"initial.speed must be within \+-5 m/s, got ") as err:
        InitialCondition(speed=speed)
    assert f"{speed:g}" in str(err.value) and "\n" not in str(err.value)


@pytest.mark.parametrize("speed", [MAX_START_SPEED, -MAX_START_SPEED, 0.0, 0.75, -1.0, 1.4])
def test_start_speeds_up_to_5_m_s_either_way_are_kept(speed):
    assert InitialCondition(speed=speed).speed == speed


def test_a_config_s_start_speed_is_refused_naming_the_file():
    from biped.sim.config import SimConfig

    with pytest.raises(BipedError, match=r"initial.speed must be within .* \(in \[initial\] of run.toml\)"):
        SimConfig.from_mapping({"initial": {"speed": 1e6}}, source="run.toml")


@pytest.mark.parametrize("where", ["grid", "sampling"])
def test_the_start_speed_axis_refuses_it_by_its_name(where):
    """robustness --start-speeds 1e6 ran its walks (each fell at once); [sampling] start_speeds too."""
    if where == "grid":
        from biped.experiments.robustness import Grid

        with pytest.raises(BipedError, match=r"start_speeds must be at most 5 m/s, got 1e\+06"):
            Grid(start_speeds=(0.5, 1e6))
    else:
        from biped.experiments.sampling import SamplingConfig

        with pytest.raises(BipedError, match=r"sampling.start_speeds must be at most 5 m/s, got 1e\+06"):
            SamplingConfig(start_speeds=(0.3, 1e6))


@pytest.mark.parametrize("name", ["torso_pitch", "swing_thigh", "swing_knee"])
@pytest.mark.parametrize("angle", [1e6, 3.2, 180.0])
def test_an_initial_angle_beyond_half_a_turn_is_refused(name, angle):
    """1e6 rad diverged at the first tick, 180 (degrees meant) fell at once: both were walked without a word."""
    with pytest.raises(BipedError, match=rf"initial.{name} must be within \+-pi rad .*got {re.escape(f'{angle:g}')}; give the angle in radians"):
        InitialCondition(**{name: angle})
    if name != "swing_knee":
        with pytest.raises(BipedError, match=rf"initial.{name} must be within \+-pi rad"):
            InitialCondition(**{name: -angle})


@pytest.mark.parametrize("name", ["torso_pitch", "swing_thigh", "swing_knee"])
def test_initial_angles_up_to_pi_are_kept(name):
    assert getattr(InitialCondition(**{name: 3.14}), name) == 3.14
