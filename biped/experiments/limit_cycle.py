"""Does the gait enter a limit cycle?  The Poincaré return map, its fixed point and Floquet multipliers.

The paper says the learned robot "enters an optimum limit cycle in a finite
time" but watched it for 5.5 s.  :func:`analyze` walks the robot much longer
(30 s by default) and checks the claim the way a limit cycle is defined: the
walk's Poincaré map has a fixed point, the section points reach it and stay
there, and the map's linearisation there (the Floquet multipliers) contracts.

Generic part (no MuJoCo; tested on systems with a known answer):

* :func:`floquet`: the Jacobian of any map ``P: R^n -> R^n`` by central
  differences (or a least-squares line over several multiples of the step)
  and its eigenvalues, largest magnitude first, with standard errors and
  :func:`multiplier_interval` for the uncertainty of the largest;
* :func:`principal_floquet`: the same along the principal directions of a
  cloud of points around the fixed point (the directions the map's orbit
  actually moves in);
* :func:`convergence`: the distance of each section point to the fixed
  point in a scaled norm, and the step from which it stays within a tolerance.

The biped's section, and every choice made:

* **Section**: the first control tick after a Support Exchange (a
  trajectory's ``exchange_states``).  A section point is written in
  support/swing terms (left and right mirrored), so one step is one return of
  the map; :func:`analyze` checks that the support alternates.  Coordinates
  (:data:`COORDINATES`, 22): the 17 mechanical ones of
  :func:`biped.sim.state.section_vector` (hip height, torso pitch, support
  then swing hip/knee/ankle angles, hip forward and vertical speed, pitch
  rate, the six joint rates; rootx is dropped since walking is translation
  invariant) and the controller's memory: the filtered foot forces (support,
  swing) and the three role integrals.  The touch readings and the solver's
  warm start are kept from the base state: the readings only feed the force
  filter, which has forgotten them (0.82 per tick) by the next exchange.
* **Norm**: each mechanical coordinate divided by the project's
  :data:`~biped.sim.state.SECTION_SCALE` (0.01 m, 0.05 rad, 0.1 m/s,
  0.5 rad/s, a typical step-to-step change), root mean square over the 17.
  The controller's memory is not in the distance: at the section it is a
  function of the last few ticks and jumps with them.
* **Tolerance** :data:`TOLERANCE` = 1.0 in that norm, about one and a half
  control ticks of motion.  Every event of the controller happens on a 3 ms
  tick, so the section point can only be placed to within the motion of one
  tick (measured: a median 0.7 in this norm for both shipped gaits,
  reported as ``tick_motion``).  ``converged_step`` is the first section
  index (0 = the first exchange) from which every later point stays within
  the tolerance, with at least :data:`MIN_TAIL` points from there on.
* **Fixed point**: the mean of the section points of the second half of the
  walk (the *tail*, at least :data:`MIN_TAIL` points).  It is not refined by
  Newton's method: the map is smooth only on tiny pieces (below), so a Newton
  step lands on another piece.  ``band`` is the tail's RMS distance to it:
  how wide the cycle jitters.
* **Why step sizes are delicate.**  Because every event is on a tick, the
  one-step map is smooth only on pieces where no event moves by a tick.  On
  the shipped gaits those pieces are about 1e-4 of SECTION_SCALE wide, and
  between them the map jumps by about the band's width.  So a difference
  quotient over 1e-4 measures the slope inside one piece, and one over the
  band's width measures the map at the scale the gait lives on.
* **Floquet multipliers** (``floquet_multipliers``, ``max_floquet``,
  ``stable``): least-squares slopes of the one-step map along the principal
  directions of the tail's section points (PCA of the 17 mechanical
  coordinates in SECTION_SCALE units), at +-1..:data:`FD_POINTS` times
  :data:`FD_STEP` times the tail's standard deviation along each direction.
  Those steps cross many pieces, so the slopes include the feedback of events
  moving by ticks, which is what keeps a walking robot on its cycle.  The
  perturbations stay in the directions real section points spread in, so
  they respect the constraints (feet on the ground, straight knee against the
  kneecap, a torso held stiff); directions in which the tail spreads less than
  :data:`PINNED` are pinned by those constraints and left out (their
  multipliers are not resolved; they cannot be large, or the jitter would
  pile up in them).  Each perturbed point becomes a
  :class:`~biped.sim.state.SimState` by :func:`state_at` (mirrored back to
  right/left for the base state's support; the base is the real tail state
  nearest the fixed point, the controller's memory is the fixed point's) and
  is simulated for one step (``stop_after_steps=1``).  The jumps make the
  slopes noisy: ``max_floquet_interval`` is the 16-84 % range of max |lambda|
  over Jacobians redrawn within the slopes' standard errors (noise mostly
  raises the largest magnitude, so the range lies above the estimate: read
  its top as a cautious bound).  If the tail
  does not spread at all (a cycle repeating exactly), the local multipliers
  are used.
* **Local multipliers** (``local_multipliers``): central differences in
  every coordinate with steps of :data:`LOCAL_STEP` (1e-4) SECTION_SCALE,
  divided by 4 (up to 4 times) until neither perturbed step moves any event
  by a tick.  They are the exact derivative of the sampled system inside one
  piece: what would decide the stability of an exactly periodic orbit.  They
  change much from one section point to another (3.1, 18 and 175 at three
  tail points of ``paper``) because they leave out the tick-moving feedback; above
  1 they explain why the gait never repeats exactly but jitters in its band.

How to read the multipliers: the filtered forces and the swing-ankle integral
do not influence the next step (forgotten or reset before they are used), so
the local Jacobian has zero columns and multipliers of exactly 0 for them;
the section constraint (the new support's filtered force has just passed the
old one's) and the contacts tie other coordinates together and give more
multipliers near 0.  Stability is decided by the few largest.

Step lengths and periods come from the support ankle's x and the time at each
exchange (the first from the start of the walk); the cycle's speed and cost
of transport are over the tail.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

from biped.control.gains import Gains, load_gains
from biped.errors import BipedError, check_finite_number
from biped.sim.config import SimConfig
from biped.sim.state import SECTION_NAMES, SECTION_SCALE, SimState, section_vector
from biped.sim.trajectory import QPOS_NAMES, TORQUE_NAMES, Trajectory

# --- generic math ----------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class FloquetResult:
    """The linearisation of a return map at a point.

    Attributes:
      jacobian: (n, n), d P_i / d x_j in the map's own coordinates.
      multipliers: (n,) complex eigenvalues of ``jacobian``, largest magnitude first.
      residual: (n, n), the RMS misfit of each entry's line fit, in output
        units (0 where the fit has no spare samples, as a central difference).
      stderr: (n, n), each slope's standard error (0 where it has none).
      failed: indices of columns with no usable sample (NaN, and so are the multipliers).
      evaluations: how many times the map was called.
    """

    jacobian: np.ndarray
    multipliers: np.ndarray
    residual: np.ndarray
    stderr: np.ndarray
    failed: tuple[int, ...]
    evaluations: int

    @property
    def max_multiplier(self) -> float:
        """The largest |lambda| (NaN if a column failed or there is none)."""
        return float(np.abs(self.multipliers[0])) if self.multipliers.size else float("nan")


def sorted_eigenvalues(matrix: np.ndarray) -> np.ndarray:
    """The eigenvalues of ``matrix`` (n, n), largest magnitude first (all NaN if an entry is)."""
    matrix = np.asarray(matrix, dtype=float)
    if matrix.size == 0:
        return np.zeros(0, dtype=complex)
    if not np.all(np.isfinite(matrix)):
        return np.full(matrix.shape[0], np.nan, dtype=complex)
    values = np.linalg.eigvals(matrix).astype(complex)
    return values[np.lexsort((-values.imag, -values.real, -np.round(np.abs(values), 12)))]


def floquet(
    return_map: Callable[[np.ndarray], np.ndarray | None],
    point: Sequence[float],
    steps: Sequence[float],
    *,
    points: int = 1,
    retries: int = 0,
    shrink: float = 4.0,
    columns: Sequence[int] | None = None,
) -> FloquetResult:
    """The Jacobian of ``return_map`` at ``point`` by finite differences, and its eigenvalues.

    Column ``j`` is the slope of ``return_map(point + t e_j)`` against ``t``:
    with ``points = 1`` the central difference over ``t = +-steps[j]``; with
    ``points = m`` the least-squares line through ``t = 0`` and
    ``t = +-k steps[j]``, ``k = 1..m`` (the same for a linear map; for a map
    that is smooth only piecewise, the slope over the whole range).

    The map may return None where it cannot be evaluated (a robot that fell,
    a step off the smooth piece the caller wants).  A column with such a
    sample is evaluated again with its step divided by ``shrink``, up to
    ``retries`` times; then the samples it has are fitted (a central
    difference with one side missing becomes one-sided), and a column with
    none is marked failed.

    Args:
      return_map: ``P(x) -> x'``, arrays of shape (n,), or None.
      point: (n,), where to linearise (typically the fixed point).
      steps: (n,), each coordinate's step, > 0, in its own units.
      points: step multiples per side (>= 1).
      retries: how many times to shrink the step of a column with a missing sample.
      shrink: the factor a retried step is divided by (> 1).
      columns: differentiate only along these coordinates (default all); the
        others' columns are 0.

    Returns:
      :class:`FloquetResult`.

    Raises:
      BipedError: for mismatched shapes, non-positive steps, points < 1, or a
        map that cannot be evaluated at ``point``.
    """
    x0 = np.asarray(point, dtype=float)
    h = np.asarray(steps, dtype=float)
    if x0.ndim != 1 or h.shape != x0.shape:
        raise BipedError(f"point and steps must be 1-D of the same length, got shapes {x0.shape} and {h.shape}")
    if not np.all(np.isfinite(h)) or np.any(h <= 0):
        raise BipedError("every finite-difference step must be finite and > 0")
    if isinstance(points, bool) or not isinstance(points, int) or points < 1:
        raise BipedError(f"points must be an integer >= 1, got {points!r}")
    if not shrink > 1:
        raise BipedError(f"shrink must be > 1, got {shrink}")
    n = x0.size
    calls = 0

    def evaluate(x):
        nonlocal calls
        calls += 1
        y = return_map(x)
        return None if y is None else np.asarray(y, dtype=float)

    y0 = evaluate(x0)
    if y0 is None or y0.shape != x0.shape:
        raise BipedError(
            f"the return map must give an array of shape {x0.shape} at the linearisation point, got "
            f"{None if y0 is None else y0.shape}"
        )
    todo = range(n) if columns is None else sorted({int(j) for j in columns})
    jac = np.zeros((n, n))
    residual = np.zeros((n, n))
    stderr = np.zeros((n, n))
    failed = []
    for j in todo:
        step = h[j]
        for _attempt in range(retries + 1):
            ts, ys = [0.0], [y0]
            for k in range(1, points + 1):
                for sign in (1.0, -1.0):
                    x = x0.copy()
                    x[j] += sign * k * step
                    y = evaluate(x)
                    if y is not None:
                        ts.append(sign * k * step)
                        ys.append(y)
            if len(ts) == 2 * points + 1:
                break
            step /= shrink
        if len(ts) < 2:
            failed.append(j)
            jac[:, j] = np.nan
            continue
        t, y = np.array(ts), np.array(ys)
        if points == 1 and len(ts) == 3:  # the central difference, exactly
            jac[:, j] = (y[1] - y[2]) / (t[1] - t[2])
            continue
        design = np.column_stack([t, np.ones_like(t)])
        coef, *_ = np.linalg.lstsq(design, y, rcond=None)
        jac[:, j] = coef[0]
        if len(ts) > 2:
            misfit = y - design @ coef
            residual[:, j] = np.sqrt(np.mean(misfit**2, axis=0))
            stderr[:, j] = np.sqrt(np.sum(misfit**2, axis=0) / (len(ts) - 2) / np.sum((t - t.mean()) ** 2))
    return FloquetResult(jac, sorted_eigenvalues(jac), residual, stderr, tuple(failed), calls)


def multiplier_interval(
    result: FloquetResult, *, seed: int = 0, draws: int = 400, level: float = 0.68
) -> tuple[float, float] | None:
    """The central ``level`` range of max |lambda| over Jacobians redrawn within their standard errors.

    Each draw adds independent normal errors (each entry's ``stderr``) to
    the Jacobian.  Returns ``(low, high)``, or None for a Jacobian with NaNs.
    """
    jac = result.jacobian
    if jac.size == 0 or not np.all(np.isfinite(jac)):
        return None
    rng = np.random.default_rng(seed)
    largest = [np.abs(np.linalg.eigvals(jac + result.stderr * rng.standard_normal(jac.shape))).max() for _ in range(draws)]
    tail = 50 * (1 - level)
    low, high = np.percentile(largest, [tail, 100 - tail])
    return float(low), float(high)


@dataclasses.dataclass(frozen=True)
class PrincipalFloquet:
    """:func:`floquet` along the principal directions of a cloud of points.

    Attributes:
      result: the linearisation of the reduced map ``z -> V^T (P(c + V z) - c)``.
      directions: (n, r), the orthonormal directions V, largest spread first.
      spreads: (r,), the cloud's standard deviation along each.
      pinned: how many directions spread less than ``min_spread`` and were left out.
    """

    result: FloquetResult
    directions: np.ndarray
    spreads: np.ndarray
    pinned: int

    def mode(self, index: int = 0) -> np.ndarray:
        """(n,) the eigenvector of multiplier ``index`` in the full coordinates (real part),
        scaled so that its largest component is +1."""
        values, vectors = np.linalg.eig(self.result.jacobian)
        order = np.lexsort((-values.imag, -values.real, -np.round(np.abs(values), 12)))
        v = self.directions @ np.real(vectors[:, order[index]])
        return v / v[np.argmax(np.abs(v))]


def principal_floquet(
    return_map: Callable[[np.ndarray], np.ndarray | None],
    center: Sequence[float],
    cloud: Sequence[Sequence[float]],
    *,
    min_spread: float,
    step: float = 1.0,
    points: int = 4,
) -> PrincipalFloquet:
    """Linearises ``return_map`` at ``center`` along the directions ``cloud`` spreads in.

    The directions are the principal axes of ``cloud - center`` (k, n) whose
    standard deviation is at least ``min_spread``; along each, the slope is
    fitted over ``+-1..points`` times ``step`` times that deviation.

    Returns:
      :class:`PrincipalFloquet` (with r = 0 directions if the cloud does not spread).
    """
    c = np.asarray(center, dtype=float)
    pts = np.atleast_2d(np.asarray(cloud, dtype=float)) - c
    if pts.shape[1] != c.size:
        raise BipedError(f"cloud points must have {c.size} coordinates, got shape {pts.shape}")
    second = pts.T @ pts / max(1, pts.shape[0] - 1)
    values, vectors = np.linalg.eigh(second)
    order = np.argsort(-values)
    spreads = np.sqrt(np.clip(values[order], 0.0, None))
    keep = spreads >= min_spread
    directions, spreads = vectors[:, order][:, keep], spreads[keep]
    if not keep.any():
        empty = FloquetResult(np.zeros((0, 0)), np.zeros(0, dtype=complex), np.zeros((0, 0)), np.zeros((0, 0)), (), 0)
        return PrincipalFloquet(empty, directions, spreads, int(keep.size))

    def reduced(z):
        y = return_map(c + directions @ z)
        return None if y is None else directions.T @ (np.asarray(y, dtype=float) - c)

    result = floquet(reduced, np.zeros(spreads.size), step * spreads, points=points)
    return PrincipalFloquet(result, directions, spreads, int((~keep).sum()))


@dataclasses.dataclass(frozen=True)
class Convergence:
    """How a sequence of section points approaches a fixed point.

    Attributes:
      distances: (k,), each point's scaled RMS distance to the fixed point.
      tolerance: the distance below which a point counts as on the cycle.
      converged_step: the first index from which every later distance is
        within the tolerance (with at least ``min_tail`` points from there
        on), or None.
    """

    distances: np.ndarray
    tolerance: float
    converged_step: int | None

    @property
    def converged(self) -> bool:
        return self.converged_step is not None


def scaled_distance(points, fixed_point, scale) -> np.ndarray:
    """sqrt(mean_i ((x_i - x*_i) / scale_i)^2) for each row of ``points`` (k, n); shape (k,)."""
    diff = (np.atleast_2d(np.asarray(points, dtype=float)) - np.asarray(fixed_point, dtype=float)) / np.asarray(scale, dtype=float)
    return np.sqrt(np.mean(diff**2, axis=1))


def convergence(points, fixed_point, scale, *, tolerance: float, min_tail: int = 1) -> Convergence:
    """The distance of every point to ``fixed_point`` and the step from which it stays close.

    Args:
      points: (k, n) section points in order.
      fixed_point: (n,).
      scale: (n,), > 0, each coordinate's unit for the distance.
      tolerance: > 0, in the scaled RMS norm (:func:`scaled_distance`).
      min_tail: how many points at least must lie from the converged step on
        (a sequence that dips in at its very end has not shown that it stays).

    Returns:
      :class:`Convergence`.
    """
    tolerance = check_finite_number(tolerance, "tolerance")
    if tolerance <= 0:
        raise BipedError(f"tolerance must be > 0, got {tolerance}")
    scale = np.asarray(scale, dtype=float)
    if np.any(scale <= 0):
        raise BipedError("every scale must be > 0")
    pts = np.asarray(points, dtype=float)
    if pts.size == 0:
        return Convergence(np.zeros(0), tolerance, None)
    d = scaled_distance(pts, fixed_point, scale)
    outside = np.flatnonzero(~(d <= tolerance))  # NaN counts as outside
    first = 0 if outside.size == 0 else int(outside[-1]) + 1
    return Convergence(d, tolerance, first if d.size - first >= max(1, min_tail) else None)


# --- the biped's section ---------------------------------------------------------------

CONTROLLER_NAMES = (
    "support_force", "swing_force",  # N, filtered foot forces
    "support_hip_integral", "swing_hip_integral", "swing_ankle_integral",  # rad s
)  # fmt: skip
#: The section coordinates: biped.sim.state.SECTION_NAMES, then the controller's memory.
COORDINATES = tuple(SECTION_NAMES) + CONTROLLER_NAMES
N_MECHANICAL = len(SECTION_NAMES)  # 17
#: Each coordinate's unit: SECTION_SCALE, then 10 N for forces and 0.01 rad s for integrals.
SCALE = np.concatenate([SECTION_SCALE, [10.0, 10.0, 0.01, 0.01, 0.01]])

DURATION = 30.0  # s, the default walk analysed
TOLERANCE = 1.0  # scaled RMS distance: about 1.5 control ticks of motion at the section
MIN_TAIL = 4  # section points at least in the tail, and after the converged step
FD_STEP = 1.0  # finite-difference step, in the tail's standard deviations along a direction
FD_POINTS = 4  # step multiples per side of each least-squares slope
PINNED = 0.1  # SCALE units: a direction the tail spreads less in is left out
LOCAL_STEP = 1e-4  # local central-difference step, in SCALE units
LOCAL_RETRIES = 4  # times a local step is divided by 4 while an event moves by a tick

_RIGHT, _LEFT = slice(3, 6), slice(6, 9)  # hip, knee, ankle qpos/qvel columns


def section_point(state: SimState) -> np.ndarray:
    """``state`` as a point of the section in support/swing terms (:data:`COORDINATES`), shape (22,)."""
    c = state.controller
    f_right, f_left = c.filtered_force
    forces = (f_right, f_left) if c.state.support == "right" else (f_left, f_right)
    return np.concatenate([section_vector(state), forces, c.integrals])


def state_at(point: Sequence[float], base: SimState) -> SimState:
    """The SimState whose section point is ``point``; support, rootx, time, touch readings,
    warm start and FSM state are ``base``'s (the inverse of :func:`section_point`)."""
    x = np.asarray(point, dtype=float)
    if x.shape != (len(COORDINATES),):
        raise BipedError(f"a section point has {len(COORDINATES)} coordinates, got shape {x.shape}")
    right = base.controller.state.support == "right"
    sup, swg = (_RIGHT, _LEFT) if right else (_LEFT, _RIGHT)
    qpos, qvel = base.qpos.copy(), base.qvel.copy()
    qpos[1:3], qpos[sup], qpos[swg] = x[0:2], x[2:5], x[5:8]
    qvel[0:3], qvel[sup], qvel[swg] = x[8:11], x[11:14], x[14:17]
    forces = (float(x[17]), float(x[18])) if right else (float(x[18]), float(x[17]))
    controller = dataclasses.replace(base.controller, filtered_force=forces, integrals=tuple(float(v) for v in x[19:22]))
    return base.replace(qpos=qpos, qvel=qvel, controller=controller)


def _schedule(traj: Trajectory) -> tuple:
    """The ticks at which some leg changes its mode, and the episode's length in ticks."""
    changes = np.flatnonzero(np.any(np.diff(traj.leg_mode, axis=0) != 0, axis=1))
    return traj.time.size, tuple(changes.tolist())


@dataclasses.dataclass(frozen=True)
class StepMap:
    """The one-step return map from ``base``'s support, in SCALE units: z -> z' (or None).

    ``z`` is a section point divided by :data:`SCALE`.  None when the robot
    falls, or takes no step within ``horizon`` s, or (with ``schedule``) when
    some event of the step happens on another tick than in ``schedule``.
    """

    gains: Gains
    base: SimState
    sim: SimConfig
    horizon: float  # s
    schedule: tuple | None = None

    def run(self, z: np.ndarray) -> Trajectory:
        from biped.sim.simulate import simulate

        return simulate(
            self.gains, start=state_at(np.asarray(z) * SCALE, self.base), duration=self.horizon, stop_after_steps=1,
            spec=self.sim.robot, controller=self.sim.controller, slope_deg=self.sim.episode.slope_deg,
            record="fitness" if self.schedule is None else "full",
        )  # fmt: skip

    def __call__(self, z: np.ndarray) -> np.ndarray | None:
        traj = self.run(z)
        end = traj.final_state
        if traj.summary["fell"] or end is None or end.controller.state.support == self.base.controller.state.support:
            return None
        if self.schedule is not None and _schedule(traj) != self.schedule:
            return None
        return section_point(end) / SCALE


def local_floquet(gains: Gains | str, base: SimState, sim: SimConfig | None = None, *, horizon: float = 5.0) -> FloquetResult:
    """The local linearisation of the one-step map at section state ``base``, in SCALE units.

    Central differences with steps of :data:`LOCAL_STEP`, accepted only where
    both perturbed steps keep every event on the base step's tick (else the
    step is divided by 4, up to :data:`LOCAL_RETRIES` times, and a one-sided
    difference is used if one side keeps them).
    """
    gains = load_gains(gains)
    probe = StepMap(gains, base, sim or SimConfig(), horizon, schedule=())
    z0 = section_point(base) / SCALE
    step_map = dataclasses.replace(probe, schedule=_schedule(probe.run(z0)))
    return floquet(step_map, z0, np.full(z0.size, LOCAL_STEP), points=1, retries=LOCAL_RETRIES)


# --- the analysis ----------------------------------------------------------------------


@dataclasses.dataclass
class CycleAnalysis:
    """What :func:`analyze` found (distances in the scaled RMS norm of the module doc).

    Attributes:
      converged: the section points reached the fixed point and stayed within ``tolerance``.
      converged_step: the first section index (0 = first exchange) from which they stay, or None.
      reason: one line saying why (or that) the walk converged.
      fixed_point: coordinate name -> value (m, rad, m/s, rad/s, N, rad s); {} without a tail.
      floquet_multipliers: complex, largest magnitude first ([] without a tail).
      max_floquet: their largest magnitude, or None.
      max_floquet_interval: 16-84 % range of max |lambda| within the slopes' errors, or None.
      stable: every multiplier has magnitude below 1.
      dominant_mode: coordinate name -> component of the largest multiplier's mode (max +1).
      local_multipliers, max_local_floquet: the local (one tick pattern) linearisation.
      distances: each section point's distance to the fixed point.
      tolerance: the convergence tolerance.
      band: RMS distance of the tail's points to the fixed point; tick_motion: median
        distance a section point moves in one control tick.
      tail_start: index of the first tail point.
      step_lengths_m, step_periods_s: per step, from the previous exchange (or the start).
      speed_mps, cost_of_transport: over the tail (None without one).
      summary: the walk's trajectory summary.
      fd: how the multipliers were computed.
      trajectory: the walk (full record; not serialised).
    """

    converged: bool
    converged_step: int | None
    reason: str
    summary: dict[str, Any]
    tolerance: float
    step_lengths_m: list[float]
    step_periods_s: list[float]
    fixed_point: dict[str, float] = dataclasses.field(default_factory=dict)
    floquet_multipliers: list[complex] = dataclasses.field(default_factory=list)
    max_floquet: float | None = None
    max_floquet_interval: tuple[float, float] | None = None
    stable: bool = False
    dominant_mode: dict[str, float] = dataclasses.field(default_factory=dict)
    local_multipliers: list[complex] = dataclasses.field(default_factory=list)
    max_local_floquet: float | None = None
    distances: list[float] = dataclasses.field(default_factory=list)
    band: float | None = None
    tick_motion: float | None = None
    tail_start: int | None = None
    speed_mps: float | None = None
    cost_of_transport: float | None = None
    fd: dict[str, Any] = dataclasses.field(default_factory=dict)
    trajectory: Trajectory | None = dataclasses.field(default=None, repr=False)

    @property
    def steps(self) -> int:
        return int(self.summary["steps"])

    def cycle_mean(self, per_step: Sequence[float]) -> float | None:
        """The mean of a per-step list over the tail (over every step without a tail)."""
        values = per_step[self.tail_start :] if self.tail_start is not None else per_step
        return float(np.mean(values)) if len(values) else None

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready mapping: multipliers as [re, im] pairs (and magnitudes), NaN as None."""

        def pairs(values):
            return [[_num(v.real), _num(v.imag)] for v in values]

        return {
            "converged": self.converged,
            "converged_step": self.converged_step,
            "reason": self.reason,
            "max_floquet": _num(self.max_floquet),
            "max_floquet_interval": None if self.max_floquet_interval is None else [_num(v) for v in self.max_floquet_interval],
            "stable": self.stable,
            "floquet_multipliers": pairs(self.floquet_multipliers),
            "floquet_magnitudes": [_num(abs(v)) for v in self.floquet_multipliers],
            "dominant_mode": {k: _num(v) for k, v in self.dominant_mode.items()},
            "max_local_floquet": _num(self.max_local_floquet),
            "local_multipliers": pairs(self.local_multipliers),
            "fixed_point": {k: _num(v) for k, v in self.fixed_point.items()},
            "tolerance": self.tolerance,
            "band": _num(self.band),
            "tick_motion": _num(self.tick_motion),
            "distances": [_num(v) for v in self.distances],
            "tail_start": self.tail_start,
            "steps": self.steps,
            "step_length_m": _num(self.cycle_mean(self.step_lengths_m)),
            "step_period_s": _num(self.cycle_mean(self.step_periods_s)),
            "step_lengths_m": [_num(v) for v in self.step_lengths_m],
            "step_periods_s": [_num(v) for v in self.step_periods_s],
            "speed_mps": _num(self.speed_mps),
            "cost_of_transport": _num(self.cost_of_transport),
            "summary": self.summary,
            "fd": self.fd,
        }


def _num(value) -> float | None:
    if value is None:
        return None
    value = float(value)
    return value if math.isfinite(value) else None


def _energy(traj: Trajectory, t_start: float, t_end: float) -> float:
    """Eq. (9) over the ticks in [t_start, t_end): the sum of |tau dtheta| over the motors, J."""
    i0, i1 = np.searchsorted(traj.time, [t_start - 1e-9, t_end - 1e-9])
    columns = [QPOS_NAMES.index(name) for name in TORQUE_NAMES]
    angles = traj.qpos[i0 : i1 + 1, columns]
    return float(np.abs(traj.torque[i0:i1] * np.diff(angles, axis=0)).sum())


def analyze(
    gains: Gains | str,
    *,
    duration: float = DURATION,
    sim: SimConfig | None = None,
    tolerance: float = TOLERANCE,
    fd_step: float = FD_STEP,
    fd_points: int = FD_POINTS,
    local: bool = True,
    seed: int = 0,
) -> CycleAnalysis:
    """Walks the robot for ``duration`` s and analyses its walking cycle (see the module doc).

    Args:
      gains: the controller's gains, or a name or file for :func:`load_gains`.
      duration: s of walking (the paper's 5.5 s is too short to tell).
      sim: robot, controller, initial condition and slope (its episode
        duration and pushes are not used); default ``SimConfig()``.
      tolerance: convergence tolerance, scaled RMS distance (> 0).
      fd_step: finite-difference step, in the tail's standard deviations (> 0).
      fd_points: step multiples per side of each slope (>= 1).
      local: also compute the local multipliers (about 50 more one-step runs).
      seed: for the redrawn Jacobians of ``max_floquet_interval``.

    Returns:
      :class:`CycleAnalysis`.  A walk that falls, or is too short to have a
      tail, gives ``converged=False`` and the reason, never an exception.

    Raises:
      BipedError: for bad arguments (unknown gains, a duration <= 0, ...).
    """
    from biped.sim.simulate import simulate

    gains = load_gains(gains)
    duration = check_finite_number(duration, "duration")
    if duration <= 0:
        raise BipedError(f"duration must be > 0 s, got {duration}")
    tolerance = check_finite_number(tolerance, "tolerance")
    if tolerance <= 0:
        raise BipedError(f"tolerance must be > 0, got {tolerance}")
    fd_step = check_finite_number(fd_step, "fd_step")
    if fd_step <= 0:
        raise BipedError(f"fd_step must be > 0, got {fd_step}")
    sim = sim or SimConfig()
    traj = simulate(
        gains, duration=duration, spec=sim.robot, controller=sim.controller, initial=sim.initial,
        slope_deg=sim.episode.slope_deg, record="full",
    )  # fmt: skip
    summary, states = traj.summary, traj.exchange_states
    rows = np.minimum(np.searchsorted(traj.time, [s.time - 1e-9 for s in states]).astype(int), max(0, traj.time.size - 1))
    times = np.array([s.time for s in states])
    ankle_x = traj.support_ankle_x[rows] if states else np.zeros(0)
    start_x = traj.support_ankle_x[0] if traj.time.size else 0.0
    result = CycleAnalysis(
        converged=False, converged_step=None, reason="", summary=summary, tolerance=tolerance,
        step_lengths_m=np.diff(np.concatenate([[start_x], ankle_x])).tolist(),
        step_periods_s=np.diff(np.concatenate([[0.0], times])).tolist(), trajectory=traj,
    )  # fmt: skip
    supports = [s.controller.state.support for s in states]
    repeated = [k for k in range(len(supports) - 1) if supports[k] == supports[k + 1]]
    if repeated:
        result.reason = f"the support did not alternate at exchanges {repeated[0]} and {repeated[0] + 1}"
        return result
    if summary["fell"]:
        result.reason = (
            f"fell at {summary['balance_time_s']:.2f} s ({summary['fall_reason']}) after {summary['steps']} steps, "
            "before settling into a cycle"
        )
        return result
    if len(states) < 2 * MIN_TAIL:
        result.reason = (
            f"only {len(states)} support exchanges in {duration:g} s; {2 * MIN_TAIL} are needed to find a fixed "
            "point and see the walk stay there (walk longer)"
        )
        return result

    points = np.array([section_point(s) for s in states])
    tail_start = len(points) // 2
    tail = points[tail_start:]
    center = tail.mean(axis=0)
    conv = convergence(points[:, :N_MECHANICAL], center[:N_MECHANICAL], SECTION_SCALE, tolerance=tolerance, min_tail=MIN_TAIL)
    band = float(np.sqrt(np.mean(conv.distances[tail_start:] ** 2)))
    moved = [
        scaled_distance(section_vector(s.replace(qpos=traj.qpos[r + 1], qvel=traj.qvel[r + 1])), section_vector(s), SECTION_SCALE)[0]
        for s, r in zip(states, rows)
        if r + 1 < traj.time.size
    ]
    tick_motion = float(np.median(moved)) if moved else None
    t0, t1, x0, x1 = times[tail_start], times[-1], ankle_x[tail_start], ankle_x[-1]
    result.speed_mps = float((x1 - x0) / (t1 - t0))
    energy = _energy(traj, t0, t1)
    result.cost_of_transport = energy / (sim.robot.total_mass * sim.robot.gravity * (x1 - x0)) if x1 - x0 > 0.01 else None
    result.converged, result.converged_step = conv.converged, conv.converged_step
    result.distances = conv.distances.tolist()
    result.fixed_point = dict(zip(COORDINATES, center.tolist()))
    result.band, result.tick_motion, result.tail_start = band, tick_motion, tail_start
    tick_text = "" if tick_motion is None else f", one tick moves {tick_motion:.2f}"
    if conv.converged:
        result.reason = (
            f"from step {conv.converged_step} of {len(points)} every section point stays within {tolerance:g} of "
            f"the fixed point (tail band {band:.2f}{tick_text})"
        )
    else:
        last = int(np.flatnonzero(~(conv.distances <= tolerance))[-1])
        result.reason = (
            f"the section points do not settle within {tolerance:g} of the fixed point: the tail jitters in a band "
            f"of {band:.2f}{tick_text}; step {last} of {len(points)} is still {conv.distances[last]:.2f} away"
        )

    # --- the Floquet multipliers around the fixed point ---
    nearest = tail_start + int(np.argmin(conv.distances[tail_start:]))
    base = states[nearest]
    horizon = float(5 * max(result.step_periods_s[tail_start:]) + 1.0)
    step_map = StepMap(gains, base, sim, horizon)
    z_center = center / SCALE

    def mechanical_map(zm):
        z = z_center.copy()
        z[:N_MECHANICAL] = zm
        y = step_map(z)
        return None if y is None else y[:N_MECHANICAL]

    principal = principal_floquet(
        mechanical_map, z_center[:N_MECHANICAL], tail[:, :N_MECHANICAL] / SECTION_SCALE,
        min_spread=PINNED, step=fd_step, points=fd_points,
    )  # fmt: skip
    loc = local_floquet(gains, base, sim, horizon=horizon) if local or not principal.spreads.size else None
    if loc is not None:
        result.local_multipliers = loc.multipliers.tolist()
        result.max_local_floquet = _num(loc.max_multiplier)
    if principal.spreads.size:
        lin = principal.result
        result.max_floquet_interval = multiplier_interval(lin, seed=seed)
        result.dominant_mode = dict(zip(SECTION_NAMES, principal.mode(0).tolist())) if not lin.failed else {}
        method = (
            f"least-squares slopes along the tail's {principal.spreads.size} principal directions "
            f"(spread >= {PINNED:g}), at +-1..{fd_points} x {fd_step:g} x the spread"
        )
    else:
        lin = loc
        method = "local central differences (the tail does not spread: the cycle repeats exactly)"
    result.floquet_multipliers = lin.multipliers.tolist()
    result.max_floquet = _num(lin.max_multiplier)
    result.stable = bool(lin.multipliers.size) and bool(np.all(np.abs(lin.multipliers) < 1))
    result.fd = {
        "method": method,
        "directions": principal.spreads.size,
        "pinned_directions": principal.pinned,
        "spreads": principal.spreads.tolist(),
        "evaluations": lin.evaluations,
        "failed": list(lin.failed),
        "residual": _num(np.sqrt(np.mean(lin.residual**2))) if lin.residual.size else None,
        "jacobian": [[_num(v) for v in row] for row in lin.jacobian],
        "directions_matrix": {name: [_num(v) for v in row] for name, row in zip(SECTION_NAMES, principal.directions)},
        "base_time_s": base.time,
        "base_distance": _num(conv.distances[nearest]),
    }
    if loc is not None:
        result.fd["local"] = {
            "method": f"central differences at the base state, steps {LOCAL_STEP:g} SCALE, divided by 4 "
            f"(up to {LOCAL_RETRIES} times) while an event moves by a tick",
            "evaluations": loc.evaluations,
            "failed": [COORDINATES[j] for j in loc.failed],
        }
    return result


# --- files -----------------------------------------------------------------------------

ANALYSIS_NAME = "analysis.json"
FIGURE_NAMES = ("phase_portraits.png", "convergence.png", "steps.png")


def write_analysis(analysis: CycleAnalysis, out: Path, *, title: str = "") -> list[Path]:
    """Writes ``analysis.json`` and the figures (:data:`FIGURE_NAMES`) into the folder ``out``."""
    from biped.experiments.artifacts import write_json
    from biped.viz import cycle_plots

    out = Path(out)
    write_json(out / ANALYSIS_NAME, analysis.to_dict())
    paths = [out / ANALYSIS_NAME]
    traj = analysis.trajectory
    if traj is not None and traj.is_full and traj.time.size:
        since = None
        if analysis.tail_start is not None:
            since = traj.exchange_states[analysis.tail_start].time
        elif traj.exchange_states:
            since = traj.exchange_states[max(0, len(traj.exchange_states) - 4)].time
        section_times = [s.time for s in traj.exchange_states]
        paths.append(cycle_plots.phase_portraits(traj.time, traj.qpos, traj.qvel, out / FIGURE_NAMES[0], since=since,
                                                 section_times=section_times, title=title))  # fmt: skip
    paths.append(cycle_plots.convergence_plot(
        analysis.distances, analysis.tolerance, out / FIGURE_NAMES[1], converged_step=analysis.converged_step,
        tail_start=analysis.tail_start, multipliers=analysis.floquet_multipliers,
        local_multipliers=analysis.local_multipliers, tick_motion=analysis.tick_motion, title=title,
    ))  # fmt: skip
    paths.append(cycle_plots.step_plot(analysis.step_lengths_m, analysis.step_periods_s, out / FIGURE_NAMES[2],
                                       tail_start=analysis.tail_start, title=title))  # fmt: skip
    return paths


def _complex_text(values: Sequence[complex], limit: int = 6) -> str:
    shown, seen = [], set()
    for v in values:
        if not np.isfinite(v):
            return "not computed (a finite difference failed)"
        key = (round(v.real, 3), round(abs(v.imag), 3))
        if key in seen:
            continue
        seen.add(key)
        shown.append(f"{v.real:.3f}" if abs(v.imag) < 5e-4 else f"{v.real:.3f}±{abs(v.imag):.3f}j")
        if len(shown) == limit:
            break
    return ", ".join(shown) if shown else "none"


def format_analysis(analysis: CycleAnalysis, *, title: str = "") -> str:
    """A readable multi-line report of :class:`CycleAnalysis`."""
    a = analysis
    s = a.summary
    lines = [title] if title else []
    verdict = (f"converged from step {a.converged_step} of {len(a.step_periods_s)}" if a.converged else "not converged")
    rows = [("verdict", verdict), ("why", a.reason)]
    if a.max_floquet is not None:
        interval = "" if a.max_floquet_interval is None else (
            f" ({a.max_floquet_interval[0]:.2f}..{a.max_floquet_interval[1]:.2f} within the slopes' errors)"
        )
        rows.append(("max |lambda|", f"{a.max_floquet:.3f}{interval}: {'stable' if a.stable else 'NOT stable'}"))
        rows.append(("Floquet multipliers", _complex_text(a.floquet_multipliers)))
        if a.dominant_mode:
            top = sorted(a.dominant_mode.items(), key=lambda kv: -abs(kv[1]))[:4]
            rows.append(("its mode", ", ".join(f"{k} {v:+.2f}" for k, v in top)))
    if a.max_local_floquet is not None:
        rows.append(("local max |lambda|", f"{a.max_local_floquet:.3f} (inside one tick pattern; see the docs)"))
    if a.band is not None:
        rows.append(("band / one tick", f"{a.band:.2f} / {a.tick_motion:.2f} (tolerance {a.tolerance:g}, scaled RMS)"))
    length, period = a.cycle_mean(a.step_lengths_m), a.cycle_mean(a.step_periods_s)
    if length is not None:
        where = "tail mean" if a.tail_start is not None else "mean"
        rows.append(("step", f"{length:.3f} m, {period:.3f} s ({where})"))
    if a.speed_mps is not None:
        cot = "n/a" if a.cost_of_transport is None else f"{a.cost_of_transport:.3f}"
        rows.append(("cycle", f"{a.speed_mps:.3f} m/s, cost of transport {cot} (tail)"))
    status = f"fell at {s['balance_time_s']:.2f} s ({s['fall_reason']})" if s["fell"] else "walked the whole time"
    rows.append(("walk", f"{s['steps']} steps, {s['distance_m']:.2f} m in {s['duration_s']:g} s, {status}"))
    width = max(len(r[0]) for r in rows)
    lines += [f"  {label:<{width}}  {value}" for label, value in rows]
    return "\n".join(lines)
