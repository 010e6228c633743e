"""The generic return-map numerics (biped/analysis/floquet.py) on systems with a known answer."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from biped.errors import BipedError
from biped.analysis import floquet as fl

# --- generic math: a linear map with chosen eigenvalues -----------------------------------


def _linear_map(eigenvalues_block, seed=0):
    """x -> A x + b with A = S B S^-1 (B real, block diagonal) and its fixed point."""
    rng = np.random.default_rng(seed)
    n = eigenvalues_block.shape[0]
    s = rng.standard_normal((n, n)) + 3 * np.eye(n)
    a = s @ eigenvalues_block @ np.linalg.inv(s)
    b = rng.standard_normal(n)
    return a, b, np.linalg.solve(np.eye(n) - a, b)


# eigenvalues 0.9, -0.5, 0.3 +- 0.4j, 0.05
_BLOCK = np.zeros((5, 5))
_BLOCK[0, 0], _BLOCK[1, 1], _BLOCK[4, 4] = 0.9, -0.5, 0.05
_BLOCK[2:4, 2:4] = [[0.3, 0.4], [-0.4, 0.3]]
_EXPECTED = np.array([0.9, -0.5, 0.3 + 0.4j, 0.3 - 0.4j, 0.05])


@pytest.mark.parametrize("points", [1, 3])
def test_floquet_of_a_linear_map_is_exact(points):
    a, b, x_star = _linear_map(_BLOCK)
    res = fl.floquet(lambda x: a @ x + b, x_star, np.full(5, 1e-3), points=points)
    np.testing.assert_allclose(res.jacobian, a, atol=1e-9)
    np.testing.assert_allclose(res.multipliers, _sorted(_EXPECTED), atol=1e-9)
    assert res.max_multiplier == pytest.approx(0.9, abs=1e-9)
    assert res.evaluations == 1 + 2 * points * 5
    assert res.failed == ()


def _sorted(values):
    values = np.asarray(values, dtype=complex)
    return values[np.lexsort((-values.imag, -values.real, -np.round(np.abs(values), 12)))]


def test_sorted_eigenvalues_by_magnitude_then_real_then_imaginary():
    m = np.array([[0.0, -0.5], [0.5, 0.0]])  # +-0.5j
    matrix = np.zeros((3, 3))
    matrix[:2, :2], matrix[2, 2] = m, -0.7
    values = fl.sorted_eigenvalues(matrix)
    np.testing.assert_allclose(values, [-0.7, 0.5j, -0.5j], atol=1e-12)
    assert np.all(np.isnan(fl.sorted_eigenvalues(np.array([[np.nan]]))))


def test_floquet_one_sided_where_the_map_fails_and_failed_columns():
    a, b, x_star = _linear_map(_BLOCK)

    def half_defined(x):  # undefined above the fixed point in coordinate 0, everywhere off it in coordinate 1
        if x[0] > x_star[0] + 1e-12 or abs(x[1] - x_star[1]) > 1e-12:
            return None
        return a @ x + b

    res = fl.floquet(half_defined, x_star, np.full(5, 1e-3))
    np.testing.assert_allclose(res.jacobian[:, 0], a[:, 0], atol=1e-9)  # one-sided, exact for a linear map
    assert res.failed == (1,) and np.all(np.isnan(res.jacobian[:, 1])) and np.all(np.isnan(res.multipliers))
    assert math.isnan(res.max_multiplier)


def test_a_one_sided_fit_has_its_standard_error_by_hand():
    """P(x) = x (x + 1) / 2, undefined below 0, two multiples of a unit step: the line through
    (0, 0), (1, 1), (2, 3) has slope 1.5, residuals 1/6, -1/3, 1/6, so an RMS misfit sqrt(1/18) and a
    slope error sqrt((1/6) / (3 - 2) / 2) = sqrt(1/12) (t's mean is 1 here, not 0).  A central
    difference missing one side has no spare sample: both are 0."""
    res = fl.floquet(lambda x: None if x[0] < 0 else x * (x + 1) / 2, [0.0], [1.0], points=2)
    assert res.jacobian[0, 0] == pytest.approx(1.5, abs=1e-12)
    assert res.residual[0, 0] == pytest.approx(math.sqrt(1 / 18), rel=1e-12)
    assert res.stderr[0, 0] == pytest.approx(math.sqrt(1 / 12), rel=1e-12)
    res = fl.floquet(lambda x: None if x[0] < 0 else x * (x + 1) / 2, [0.0], [1.0])
    assert res.jacobian[0, 0] == pytest.approx(1.0, abs=1e-12)  # (1 - 0) / (1 - 0), one-sided
    assert (res.residual[0, 0], res.stderr[0, 0]) == (0.0, 0.0)
    with pytest.raises(BipedError, match="shrink must be > 1, got 1"):
        fl.floquet(lambda x: x, [0.0], [1.0], shrink=1.0)
    for points in (True, 2.5):  # an integer >= 1, not a flag or a fraction
        with pytest.raises(BipedError, match="points must be an integer >= 1"):
            fl.floquet(lambda x: x, [0.0], [1.0], points=points)


def test_a_two_sided_least_squares_column_by_hand():
    """P(x) = x^2 at t = 0, +-1, +-2: slope 0, intercept 2, residuals -2, -1, -1, 2, 2 (sum of squares 14 over
    5 - 2 = 3 degrees of freedom, t's squares 10): RMS misfit sqrt(14 / 5), slope error sqrt(14 / 3 / 10).
    Every sample is there, so no retry shrinks the step: 1 + 2 x 2 evaluations."""
    res = fl.floquet(lambda x: x**2, [0.0], [1.0], points=2, retries=2)
    assert res.jacobian[0, 0] == pytest.approx(0.0, abs=1e-12) and res.evaluations == 5
    assert res.residual[0, 0] == pytest.approx(math.sqrt(14 / 5), rel=1e-12)
    assert res.stderr[0, 0] == pytest.approx(math.sqrt(14 / 3 / 10), rel=1e-12)


def test_floquet_retries_with_smaller_steps():
    a, b, x_star = _linear_map(_BLOCK)
    calls = []

    def near_only(x):  # defined only within 1e-4 of the fixed point
        calls.append(x)
        return None if np.abs(x - x_star).max() > 1e-4 else a @ x + b

    res = fl.floquet(near_only, x_star, np.full(5, 1e-3), retries=2)
    np.testing.assert_allclose(res.jacobian, a, atol=1e-8)  # 1e-3 / 4 / 4 = 6e-5 is inside
    assert res.evaluations == len(calls)


def test_floquet_columns_and_bad_input():
    a, b, x_star = _linear_map(_BLOCK)
    res = fl.floquet(lambda x: a @ x + b, x_star, np.full(5, 1e-3), columns=[0, 2])
    np.testing.assert_allclose(res.jacobian[:, [0, 2]], a[:, [0, 2]], atol=1e-9)
    assert np.all(res.jacobian[:, [1, 3, 4]] == 0)
    with pytest.raises(BipedError, match="step must be"):
        fl.floquet(lambda x: x, np.zeros(2), np.array([1e-3, 0.0]))
    with pytest.raises(BipedError, match="same length"):
        fl.floquet(lambda x: x, np.zeros(2), np.ones(3))
    with pytest.raises(BipedError, match="points"):
        fl.floquet(lambda x: x, np.zeros(2), np.ones(2), points=0)
    with pytest.raises(BipedError, match="shape"):
        fl.floquet(lambda x: None, np.zeros(2), np.ones(2))


def test_multiplier_interval_collapses_without_errors_and_widens_with_them():
    a, b, x_star = _linear_map(_BLOCK)
    exact = fl.floquet(lambda x: a @ x + b, x_star, np.full(5, 1e-3))
    low, high = fl.multiplier_interval(exact)
    assert low == pytest.approx(0.9, abs=1e-9) and high == pytest.approx(0.9, abs=1e-9)
    rng = np.random.default_rng(1)
    noisy = fl.floquet(lambda x: a @ x + b + 1e-5 * rng.standard_normal(5), x_star, np.full(5, 1e-3), points=3)
    assert np.all(noisy.stderr > 0)
    low, high = fl.multiplier_interval(noisy, seed=3)
    assert low < high and low < 1.0 and high > 0.8
    assert fl.multiplier_interval(noisy, seed=3) == (low, high)  # the seed decides


def test_multiplier_interval_by_hand_and_none_without_a_jacobian():
    """A 1 x 1 Jacobian 0.9 with standard error 0.1: the draws are |0.9 + 0.1 z| for the seed's normals z,
    and the interval their central 68 %."""
    one = fl.FloquetResult(np.array([[0.9]]), np.array([0.9 + 0j]), np.zeros((1, 1)), np.array([[0.1]]), (), 3)
    z = np.random.default_rng(7).standard_normal((50, 1, 1))[:, 0, 0]
    expected = np.percentile(np.abs(0.9 + 0.1 * z), [16, 84])
    assert fl.multiplier_interval(one, seed=7, draws=50) == pytest.approx(tuple(expected), rel=1e-12)
    empty = fl.principal_floquet(lambda x: x, np.zeros(2), np.zeros((5, 2)), min_spread=0.1).result  # no spread
    assert empty.jacobian.shape == (0, 0) and fl.multiplier_interval(empty) is None
    failed = fl.floquet(lambda x: None if x[0] else x, np.zeros(2), np.ones(2))  # column 0 failed: NaN
    assert failed.failed == (0,) and fl.multiplier_interval(failed) is None


# --- a damped oscillator sampled once per period -----------------------------------------


def test_floquet_of_a_damped_oscillator_sampled_once_per_period():
    zeta, omega = 0.1, 2.0
    period = 2 * math.pi / omega  # the undamped period; the damped one is longer
    omega_d = omega * math.sqrt(1 - zeta**2)

    def stroboscopic(x):
        sol = solve_ivp(lambda t, y: [y[1], -2 * zeta * omega * y[1] - omega**2 * y[0]], (0, period), x,
                        rtol=1e-12, atol=1e-14)  # fmt: skip
        return sol.y[:, -1]

    res = fl.floquet(stroboscopic, np.zeros(2), np.full(2, 1e-3))
    expected = math.exp(-zeta * omega * period)
    np.testing.assert_allclose(np.abs(res.multipliers), [expected, expected], rtol=1e-7)
    angle = abs(np.angle(res.multipliers[0]))
    assert angle == pytest.approx(abs(math.remainder(omega_d * period, 2 * math.pi)), abs=1e-7)


# --- a nonlinear limit cycle: the Hopf normal form -----------------------------------------

_MU, _OMEGA = 0.25, 1.0
_T = 2 * math.pi / _OMEGA  # the return time to the section theta = 0
_MULTIPLIER = math.exp(-2 * _MU * _T)  # d P / d r at the cycle r = sqrt(mu)


def _radial_map(r):
    """r' = r (mu - r^2) over one turn: the section map of the Hopf normal form, in closed form."""
    r = np.asarray(r, dtype=float)
    return np.sqrt(_MU / (1 + (_MU / r**2 - 1) * math.exp(-2 * _MU * _T)))


def test_floquet_of_the_hopf_cycle_section_map():
    res = fl.floquet(_radial_map, [math.sqrt(_MU)], [1e-4])
    assert res.max_multiplier == pytest.approx(_MULTIPLIER, rel=1e-6)


def test_stroboscopic_map_of_an_autonomous_cycle_has_the_trivial_multiplier_one():
    def flow(x):
        r, theta = math.hypot(*x), math.atan2(x[1], x[0])
        r1 = float(_radial_map(r))
        return np.array([r1 * math.cos(theta + _OMEGA * _T), r1 * math.sin(theta + _OMEGA * _T)])

    res = fl.floquet(flow, [math.sqrt(_MU), 0.0], [1e-5, 1e-5])
    np.testing.assert_allclose(np.sort(np.abs(res.multipliers)), [_MULTIPLIER, 1.0], atol=1e-6)


def test_convergence_of_hopf_iterates_matches_a_plain_loop():
    r = [0.05]
    for _ in range(12):
        r.append(float(_radial_map(r[-1])))
    tol = 1e-3
    conv = fl.convergence(np.array(r)[:, None], [math.sqrt(_MU)], [1.0], tolerance=tol, min_tail=2)
    expected = [abs(v - math.sqrt(_MU)) for v in r]
    np.testing.assert_allclose(conv.distances, expected, rtol=1e-12)
    first = next(k for k in range(len(r)) if all(d <= tol for d in expected[k:]))
    assert conv.converged and conv.converged_step == first
    # the distance falls by the multiplier per step once near the cycle
    assert expected[-1] / expected[-2] == pytest.approx(_MULTIPLIER, rel=1e-2)


def test_convergence_needs_a_tail_and_treats_nan_as_outside():
    scale = [2.0, 0.5]
    pts = np.array([[4.0, 0.0], [0.2, 0.05], [0.1, 0.0], [0.0, 0.0]])
    conv = fl.convergence(pts, [0, 0], scale, tolerance=0.5)
    np.testing.assert_allclose(conv.distances[0], math.sqrt((2.0**2 + 0) / 2))
    assert conv.converged_step == 1
    assert fl.convergence(pts, [0, 0], scale, tolerance=0.5, min_tail=4).converged_step is None
    assert fl.convergence(pts, [0, 0], scale, tolerance=0.5, min_tail=3).converged_step == 1  # 3 points from there: enough
    assert fl.convergence([[2.0], [0.5]], [0.0], [1.0], tolerance=0.5).converged_step == 1  # at the tolerance: within it
    assert fl.convergence(np.vstack([pts, [np.nan, 0]]), [0, 0], scale, tolerance=0.5).converged_step is None
    assert not fl.convergence(np.zeros((0, 2)), [0, 0], scale, tolerance=0.5).converged
    with pytest.raises(BipedError, match="tolerance"):
        fl.convergence(pts, [0, 0], scale, tolerance=0)
    with pytest.raises(BipedError, match="every scale must be > 0"):
        fl.convergence(pts, [0, 0], [2.0, 0.0], tolerance=0.5)


def test_principal_floquet_finds_the_multipliers_of_the_directions_the_cloud_spans():
    a, b, x_star = _linear_map(_BLOCK, seed=2)
    rng = np.random.default_rng(0)
    cloud = x_star + rng.standard_normal((40, 5)) * 1e-2  # spans every direction
    res = fl.principal_floquet(lambda x: a @ x + b, x_star, cloud, min_spread=1e-4)
    assert res.pinned == 0 and res.directions.shape == (5, 5)
    np.testing.assert_allclose(res.result.multipliers, _sorted(_EXPECTED), atol=1e-8)
    # a cloud in the invariant plane of 0.9 and -0.5 only: those two, the rest pinned
    diag = np.diag([0.9, -0.5, 0.3, 0.2, 0.1])
    flat = np.zeros((30, 5))
    flat[:, :2] = rng.standard_normal((30, 2))
    res = fl.principal_floquet(lambda x: diag @ x, np.zeros(5), flat, min_spread=0.1)
    assert res.pinned == 3
    np.testing.assert_allclose(res.result.multipliers, [0.9, -0.5], atol=1e-9)
    mode = res.mode(0)
    assert mode[0] == pytest.approx(1.0) and np.allclose(mode[1:], 0, atol=1e-9)


def test_principal_directions_spreads_steps_and_modes_by_hand():
    """A cloud around (5, 0) at 5 - 0.1, 5, 5 + 0.1 along x: one direction, x, of standard deviation 0.1
    (the sample's, over k - 1 = 2), y pinned; the slope is fitted at +-0.1 .. +-0.4 (step 1, 4 points)."""
    a = np.array([[0.5, 0.0], [0.0, 0.2]])
    calls = []

    def linear(x):
        calls.append(x)
        return a @ (x - [5.0, 0.0]) + [5.0, 0.0]

    res = fl.principal_floquet(linear, [5.0, 0.0], [[4.9, 0.0], [5.0, 0.0], [5.1, 0.0]], min_spread=0.01)
    assert res.pinned == 1 and res.spreads == pytest.approx([0.1], rel=1e-12)
    assert abs(res.directions[0, 0]) == pytest.approx(1.0) and res.result.multipliers == pytest.approx([0.5])
    assert max(abs(x[0] - 5.0) for x in calls) == pytest.approx(0.4, rel=1e-12)
    # a spread of exactly min_spread is kept ("at least"): -1, 0, 1 along x has standard deviation 1
    exact = fl.principal_floquet(lambda x: 0.5 * x, np.zeros(2), [[-1.0, 0.0], [0.0, 0.0], [1.0, 0.0]], min_spread=1.0)
    assert exact.pinned == 1 and exact.spreads == pytest.approx([1.0]) and exact.result.multipliers == pytest.approx([0.5])
    # a mode with two components: A's eigenvector (1, 0.5) of 0.9, scaled to its largest component +1
    s = np.array([[1.0, 0.0], [0.5, 1.0]])
    b = s @ np.diag([0.9, 0.2]) @ np.linalg.inv(s)
    cloud = np.random.default_rng(4).standard_normal((20, 2))
    mode = fl.principal_floquet(lambda x: b @ x, np.zeros(2), cloud, min_spread=1e-3).mode(0)
    np.testing.assert_allclose(mode, [1.0, 0.5], atol=1e-9)


# --- the biped's section ---------------------------------------------------------------


def test_the_default_interval_is_400_draws_of_seed_0_at_68_percent_and_a_result_is_read_only():
    one = fl.FloquetResult(np.array([[0.9]]), np.array([0.9 + 0j]), np.zeros((1, 1)), np.array([[0.1]]), (), 3)
    z = np.random.default_rng(0).standard_normal((400, 1, 1))[:, 0, 0]
    expected = np.percentile(np.abs(0.9 + 0.1 * z), [16, 84])
    assert fl.multiplier_interval(one) == pytest.approx(tuple(expected), rel=1e-12)
    with pytest.raises(AttributeError):  # dataclasses.FrozenInstanceError
        one.evaluations = 4


def test_a_cloud_that_does_not_spread_calls_the_map_never():
    calls = []
    res = fl.principal_floquet(lambda x: calls.append(x) or x, np.ones(3), np.ones((4, 3)), min_spread=0.1)
    assert calls == [] and res.result.evaluations == 0 and res.pinned == 3 and res.directions.shape == (3, 0)
