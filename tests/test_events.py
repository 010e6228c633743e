import math

import pytest

from biped.control import events as ev


def test_filter_alpha_is_exact_first_order_step():
    alpha = ev.filter_alpha(0.003, 0.015)
    assert alpha == pytest.approx(1 - math.exp(-0.2))
    # a unit step reaches 1 - 1/e after one time constant (5 ticks)
    y = 0.0
    for _ in range(5):
        y += alpha * (1.0 - y)
    assert y == pytest.approx(1 - math.exp(-1))


def test_support_exchange_fires_when_the_other_foot_carries_more():
    assert ev.support_exchange(support_force=60.0, other_force=70.0)
    assert not ev.support_exchange(support_force=70.0, other_force=60.0)
    assert not ev.support_exchange(support_force=70.0, other_force=70.0)


@pytest.mark.parametrize(
    "heel, toe, leg, ready",
    [
        (50, 50, 0.0, True),  # flat and vertical
        (50, 50, 0.2, True),  # flat, already past vertical
        (50, 50, -0.04, True),  # within the tolerance
        (50, 50, -0.2, False),  # flat but the leg is still behind
        (80, 0, 0.0, False),  # on the heel only
        (0, 80, 0.0, False),  # on the toe only
    ],
)
def test_support_ready(heel, toe, leg, ready):
    assert ev.support_ready(heel, toe, leg, contact_threshold=1.0, lean_tolerance=0.05) is ready


def test_knee_stretched():
    assert ev.knee_stretched(0.0, tolerance=0.02)
    assert ev.knee_stretched(0.015, tolerance=0.02)
    assert not ev.knee_stretched(0.4, tolerance=0.02)


def test_gait_angle_reached():
    assert ev.gait_angle_reached(0.3, 0.3) and not ev.gait_angle_reached(0.29, 0.3)


def test_robot_falling():
    kw = dict(fall_height=0.46, max_airborne_time=0.03)
    assert not ev.robot_falling(0.6, 0.0, **kw)
    assert ev.robot_falling(0.4, 0.0, **kw)  # torso COM too low
    assert ev.robot_falling(0.6, 0.05, **kw)  # jumped off the ground


def test_each_events_boundary_is_where_its_docstring_puts_it():
    """At the threshold itself: a contact force *above* the threshold touches (so equal does not); the
    leg *within* the lean tolerance is ready (equal is); the knee has reached zero *within* the
    tolerance (equal has); the torso COM *below* the fall height falls (equal does not); both feet off
    for *longer than* the airborne time fall (equal do not), and the fall reason agrees."""
    assert not ev.support_ready(1.0, 50.0, 0.0, contact_threshold=1.0, lean_tolerance=0.05)
    assert not ev.support_ready(50.0, 1.0, 0.0, contact_threshold=1.0, lean_tolerance=0.05)
    assert ev.support_ready(50.0, 50.0, -0.05, contact_threshold=1.0, lean_tolerance=0.05)
    assert ev.knee_stretched(0.02, tolerance=0.02) and not ev.knee_stretched(0.0201, tolerance=0.02)
    kw = dict(fall_height=0.46, max_airborne_time=0.03)
    assert not ev.robot_falling(0.46, 0.0, **kw) and ev.robot_falling(0.4599, 0.0, **kw)
    assert not ev.robot_falling(0.6, 0.03, **kw) and ev.robot_falling(0.6, 0.0301, **kw)
    assert ev.fall_reason(0.03, 0.03) == "torso fell" and ev.fall_reason(0.0301, 0.03) == "left the ground"
