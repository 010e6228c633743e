"""The ground's shape along the walk: floor-height steps and rough ground.

A :class:`Terrain` says how high the floor is at each distance ``x`` along the
ground (m, in the ground's frame: on a slope, x runs along the slope and
heights are across it; the slope itself stays tilted gravity).  The robot's
start foot stands at x = 0 on height 0, and the ground up to
:data:`FLAT_START` is always that flat, so the initial condition is the same
on every terrain.  Two things shape the rest:

* **floor steps** ``((x, dz), ...)``: from ``x`` on, the floor is ``dz``
  higher, cumulative (negative: a step down), the standard disturbance of
  limit-cycle walkers (Hobbelen & Wisse's gait sensitivity norm);
* **rough ground**: from ``rough_start`` over ``rough_extent`` metres, pieces
  ``rough_length`` long, each at a height drawn uniformly in
  ``+-rough_height`` (NumPy's PCG64 seeded with ``rough_seed``), on top of
  the floor steps: Byl & Tedrake's stochastic terrain, whose metastability
  (the mean first-passage time) measures a walker's robustness.

The height is piecewise constant, so the world model builds it from box
geoms (:meth:`Terrain.segments`, one box per run of equal height) rather
than a MuJoCo heightfield: a heightfield is a triangulated surface that
interpolates between its samples, which would turn each edge into a ramp one
sample wide and make the height depend on the sampling; boxes have exact
vertical edges that a toe can stub.  A flat terrain (no step, no roughness)
is the plain plane model, bit for bit.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from typing import Any, Mapping

import numpy as np

from biped.errors import BipedError, check_finite_number, dataclass_from_mapping
from biped.settings import setting

#: m, the ground from x = 0 up to here is always flat at height 0: the initial condition's support
#: foot spans -0.05 to +0.10 m (the default heel and toe offsets), and its swing foot hangs behind x = 0.
FLAT_START = 0.15  # m
MAX_STEP = 0.2  # m, the largest |dz| of one floor step
MAX_HEIGHT = 0.3  # m, the largest |height| anywhere (floor steps summed, plus the roughness)
MAX_ROUGH_HEIGHT = 0.1  # m, the largest rough_height
MIN_ROUGH_LENGTH = 0.01  # m, the shortest rough piece (twice the contact spheres' diameter)
MAX_REACH = 1000.0  # m, the farthest edge or end of rough ground
MAX_FLOOR_STEPS = 200  # the most floor steps of one terrain
MAX_PIECES = 20000  # the most rough pieces of one terrain (each a box geom of the model)
#: m, how far the first box reaches behind x = 0 and the last beyond the last edge (the plane is 100 m each way).
GROUND_REACH = 100.0  # m
#: m/s, faster than the robot can move along the ground (its walking limit, a Froude number of 1, is
#: sqrt(g L) = 2.3 m/s): an episode of T s builds rough ground only up to this speed times T ahead.
REACH_SPEED = 3.0  # m/s
#: m, the rough ground an episode builds is a whole number of these (so episodes share cached models).
REACH_QUANTUM = 10.0  # m


@functools.lru_cache(maxsize=64)
def _rough_pieces(height: float, seed: int, count: int) -> np.ndarray:
    """``count`` heights uniform in +-``height`` (m), PCG64-seeded with ``seed``; read-only."""
    pieces = np.random.default_rng(seed).uniform(-height, height, count) if height > 0 else np.zeros(count)
    pieces.setflags(write=False)
    return pieces


@functools.lru_cache(maxsize=64)
def _piece_edges(start: float, length: float, extent: float, count: int) -> np.ndarray:
    """m, the ``count + 1`` edges of ``count`` pieces ``length`` long from ``start``, the last at ``start + extent``."""
    edges = start + length * np.arange(count + 1)
    edges[-1] = start + extent
    edges.setflags(write=False)
    return edges


def _number(value: Any, name: str, low: float, high: float, fix: str) -> float:
    value = check_finite_number(value, name)
    if not low <= value <= high:
        raise BipedError(f"{name} must be in [{low:g}, {high:g}] m, got {value:g}; {fix}")
    return value


@dataclasses.dataclass(frozen=True)
class Terrain:
    """The ground's height along x (see the module docstring); frozen, hashable, picklable.

    Raises:
      BipedError: naming the ``terrain.<key>`` that is out of range and the fix.
    """

    floor_steps: tuple[tuple[float, float], ...] = setting(
        (), unit="m",
        doc=f"Floor-height steps [x, dz]: from x on, the floor is dz higher (cumulative; negative: down). "
        f"x >= {FLAT_START:g} m (the start stands on the flat), dz within +-{MAX_STEP:g} m.",
    )
    rough_height: float = setting(
        0.0, unit="m", doc=f"Rough ground: each piece's height is uniform in +-rough_height (0: none; at most {MAX_ROUGH_HEIGHT:g} m)."
    )
    rough_seed: int = setting(0, unit="", doc="The seed of the rough pieces' heights (NumPy PCG64), an integer >= 0.")
    rough_length: float = setting(0.1, unit="m", doc=f"Length of each rough piece along the ground (>= {MIN_ROUGH_LENGTH:g} m).")
    rough_start: float = setting(
        0.2, unit="m",
        doc=f"Where the rough ground begins (>= {FLAT_START:g} m): past the start foot's toe, so the first "
        "footfall already lands on it.",
    )
    rough_extent: float = setting(
        80.0, unit="m", doc="How much ground is rough, from rough_start: 80 m outlasts a 60 s walk at 1.2 m/s; flat beyond."
    )
    edge_free_fall: bool = setting(
        True, unit="",
        doc="Robot Falling's airborne test allows, on this ground, the free fall off its tallest edge, sqrt(2 h / g) "
        "(flight_allowance); false: the paper's max_airborne_time alone, as on the plane. The experiments learned "
        "before the allowance existed (2026-12-21) pin false, so they learn what they learned.",
    )

    def __post_init__(self):
        steps = self.floor_steps
        if isinstance(steps, (str, bytes)) or not isinstance(steps, (list, tuple)):
            raise BipedError(f"terrain.floor_steps must be a list of [x, dz] pairs in m, got {steps!r}")
        if len(steps) > MAX_FLOOR_STEPS:
            raise BipedError(f"terrain.floor_steps has {len(steps)} steps, at most {MAX_FLOOR_STEPS}; give fewer")
        checked = []
        for step in steps:
            if isinstance(step, (str, bytes)) or not isinstance(step, (list, tuple)) or len(step) != 2:
                raise BipedError(f"terrain.floor_steps entries must be [x, dz] pairs in m, got {step!r}")
            x = _number(step[0], "terrain.floor_steps x", FLAT_START, MAX_REACH,
                        f"the ground up to {FLAT_START:g} m is the start's flat")  # fmt: skip
            dz = _number(step[1], "terrain.floor_steps dz", -MAX_STEP, MAX_STEP, "give a smaller step")
            checked.append((x, dz))
        checked.sort()
        for (a, _), (b, _) in zip(checked, checked[1:]):
            if a == b:
                raise BipedError(f"terrain.floor_steps has two steps at x = {a:g} m; give each edge once (add their dz)")
        object.__setattr__(self, "floor_steps", tuple(checked))
        object.__setattr__(self, "rough_height", _number(self.rough_height, "terrain.rough_height", 0.0, MAX_ROUGH_HEIGHT,
                                                         "give a height of 0 (flat) up to the bound"))  # fmt: skip
        if not isinstance(self.edge_free_fall, (bool, np.bool_)):
            raise BipedError(f"terrain.edge_free_fall must be true or false, got {self.edge_free_fall!r}")
        object.__setattr__(self, "edge_free_fall", bool(self.edge_free_fall))
        seed = self.rough_seed
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise BipedError(f"terrain.rough_seed must be an integer >= 0, got {seed!r}")
        object.__setattr__(self, "rough_seed", int(seed))
        object.__setattr__(self, "rough_length", _number(self.rough_length, "terrain.rough_length", MIN_ROUGH_LENGTH,
                                                         MAX_REACH, "give a longer piece"))  # fmt: skip
        object.__setattr__(self, "rough_start", _number(self.rough_start, "terrain.rough_start", FLAT_START, MAX_REACH,
                                                        f"the ground up to {FLAT_START:g} m is the start's flat"))  # fmt: skip
        object.__setattr__(self, "rough_extent", _number(self.rough_extent, "terrain.rough_extent", 0.0,
                                                         MAX_REACH - self.rough_start, "give less rough ground"))  # fmt: skip
        if self.rough_height > 0 and self.pieces > MAX_PIECES:
            raise BipedError(f"terrain.rough_extent / rough_length makes {self.pieces} rough pieces, at most {MAX_PIECES}; "
                             "give longer pieces or less rough ground")  # fmt: skip
        lowest, highest = self.bounds()
        if max(-lowest, highest) > MAX_HEIGHT:
            raise BipedError(f"the terrain reaches {lowest:+g} to {highest:+g} m, beyond +-{MAX_HEIGHT:g} m; "
                             "give smaller terrain.floor_steps dz (they add up) or rough_height")  # fmt: skip

    # --- construction --------------------------------------------------------------------
    @classmethod
    def step(cls, x: float, dz: float) -> "Terrain":
        """One floor step: from ``x`` m on, the floor is ``dz`` m higher."""
        return cls(floor_steps=((x, dz),))

    @classmethod
    def rough(cls, height: float, seed: int = 0, **fields) -> "Terrain":
        """Rough ground of heights uniform in +-``height`` m from ``rough_start`` on."""
        return cls(rough_height=height, rough_seed=seed, **fields)

    def with_step(self, x: float, dz: float) -> "Terrain":
        """This terrain with one more floor step at ``x`` (m) of ``dz`` (m)."""
        return dataclasses.replace(self, floor_steps=self.floor_steps + ((x, dz),))

    @classmethod
    def from_mapping(cls, mapping: Mapping[str, Any], *, source: str = "terrain") -> "Terrain":
        """Builds the terrain from a ``[terrain]`` table; an unknown key or bad value is a BipedError naming ``source``."""
        return dataclass_from_mapping(cls, mapping, what="terrain key", source=source)

    def to_dict(self) -> dict[str, Any]:
        out = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        out["floor_steps"] = [list(s) for s in self.floor_steps]
        return out

    # --- the shape -----------------------------------------------------------------------
    @property
    def is_flat(self) -> bool:
        """True if the floor is at height 0 everywhere (no step and no roughness, or only dz = 0
        steps): the world is then the plain plane model."""
        return self.bounds() == (0.0, 0.0)

    @property
    def pieces(self) -> int:
        """The number of rough pieces (0 without roughness)."""
        if self.rough_height == 0.0:
            return 0
        return int(math.ceil(self.rough_extent / self.rough_length - 1e-9))

    def rough_heights(self) -> np.ndarray:
        """m, each rough piece's height (read-only, ``(pieces,)``)."""
        return _rough_pieces(self.rough_height, self.rough_seed, self.pieces)

    def height(self, x) -> np.ndarray | float:
        """m, the floor's height at ``x`` (m along the ground; a float or an array of any shape).

        Right-continuous: at an edge's x the floor already has the new height.
        """
        xs = np.asarray(x, dtype=float)
        z = np.zeros(xs.shape)
        if self.floor_steps:
            edges = np.array([s[0] for s in self.floor_steps])
            levels = np.concatenate([[0.0], np.cumsum([s[1] for s in self.floor_steps])])
            z = levels[np.searchsorted(edges, xs, side="right")]
        n = self.pieces
        if n:  # the piece holding x, by the same edges as the model's boxes (segments)
            index = np.searchsorted(self._piece_edges(), xs, side="right") - 1
            inside = (index >= 0) & (index < n)
            z = z + np.where(inside, self.rough_heights()[np.clip(index, 0, n - 1)], 0.0)
        return float(z) if np.ndim(x) == 0 else z

    def _piece_edges(self) -> np.ndarray:
        """m, the rough pieces' ``pieces + 1`` edges (the last piece may be shorter)."""
        return _piece_edges(self.rough_start, self.rough_length, self.rough_extent, self.pieces)

    def check_step(self, dz: float, name: str) -> None:
        """Raises BipedError naming ``name`` if a floor step of ``dz`` m added anywhere to this
        terrain could take it beyond +-:data:`MAX_HEIGHT` (an axis' step on a config's terrain)."""
        lowest, highest = self.bounds()
        if max(-(lowest + min(dz, 0.0)), highest + max(dz, 0.0)) > MAX_HEIGHT:
            raise BipedError(f"{name} {dz:+g} m on a terrain of {lowest:+g} to {highest:+g} m could reach beyond "
                             f"+-{MAX_HEIGHT:g} m; give a smaller step or a flatter [terrain]")  # fmt: skip

    def within(self, x: float) -> "Terrain":
        """This terrain with its rough ground cut after ``x`` m (rounded up to :data:`REACH_QUANTUM`,
        at least one piece kept): the same heights up to there, so a walk that never gets that far
        is the same walk, bit for bit, on fewer box geoms (each box costs MuJoCo time at every step:
        800 of them double an evaluation's)."""
        if not self.pieces:
            return self
        wanted = REACH_QUANTUM * math.ceil(max(x - self.rough_start, 0.0) / REACH_QUANTUM)
        extent = max(min(self.rough_extent, wanted), min(self.rough_extent, self.rough_length))
        return self if extent == self.rough_extent else dataclasses.replace(self, rough_extent=extent)

    def edges(self) -> np.ndarray:
        """m, every x where the height may change, sorted."""
        xs = np.array([s[0] for s in self.floor_steps], dtype=float)
        if self.pieces:
            xs = np.concatenate([xs, self._piece_edges()])
        return np.unique(xs)

    @property
    def largest_edge(self) -> float:
        """m, the tallest edge this terrain can have: twice ``rough_height`` (two neighbouring pieces at
        +-rough_height) plus the largest |dz| of its floor steps (one may fall on a piece's edge).  A
        bound from the parameters, not from the drawn heights, so it does not depend on how much of
        the rough ground an episode builds (:meth:`within`)."""
        rough = 2.0 * self.rough_height if self.pieces else 0.0
        return rough + max((abs(dz) for _, dz in self.floor_steps), default=0.0)

    def bounds(self) -> tuple[float, float]:
        """m, the lowest and highest floor height anywhere."""
        edges = self.edges()
        heights = self.height(np.concatenate([[0.0], edges]))
        return float(np.min(heights)), float(np.max(heights))

    def segments(self) -> tuple[tuple[float, float, float], ...]:
        """The ground as runs of constant height: ``((x_from, x_to, height), ...)`` in m, in order.

        The first run starts :data:`GROUND_REACH` behind x = 0 and the last
        ends that far beyond the last edge; neighbouring pieces of equal
        height are one run.
        """
        edges = self.edges()
        starts = np.concatenate([[-GROUND_REACH], edges])
        ends = np.concatenate([edges, [max(edges[-1] if edges.size else 0.0, 0.0) + GROUND_REACH]])
        heights = self.height(starts)
        runs: list[list[float]] = []
        for a, b, h in zip(starts.tolist(), ends.tolist(), heights.tolist()):
            if runs and runs[-1][2] == h:
                runs[-1][1] = b
            else:
                runs.append([a, b, h])
        return tuple((a, b, h) for a, b, h in runs)


def check_terrain(terrain: Any, name: str = "terrain") -> Terrain | None:
    """``terrain`` as a Terrain, or None for flat ground (None or a flat Terrain); BipedError otherwise."""
    if terrain is None:
        return None
    if not isinstance(terrain, Terrain):
        raise BipedError(f"{name} must be a biped.sim.terrain.Terrain (or None for flat ground), got {type(terrain).__name__}")
    return None if terrain.is_flat else terrain


def support_ground(terrain: Terrain, physics, state) -> float:
    """m, the floor's height under the support ankle, the support read from the controller's
    ``state`` array (layout :data:`biped.control.layout.STATE`, 0 right, 1 left).

    Robot Falling tests the torso COM's height against a threshold; on uneven
    ground the episode loops raise that threshold by this height at the start
    and at every support exchange, so it measures the COM above the floor the
    robot stands on, and a walk down a flight of floor steps is not a fall.
    """
    from biped.control.layout import STATE

    side = "right" if state[STATE.at.support] == 0 else "left"
    return terrain.height(physics.measure().leg_state(side).ankle_x)


def raise_fall_height(params, base: float, terrain: Terrain | None, physics, state) -> float:
    """m, the floor under the support ankle (:func:`support_ground`; 0 on the plane), with Robot Falling's
    torso height threshold in ``params`` (layout :data:`biped.control.layout.PARAMS`) set to ``base``, the
    plane's (m), plus it.  Every episode loop that runs the compiled tick calls it at the start and at each
    support exchange (biped.simulate, the viewer's LiveEpisode, the residual environment); on the plane
    ``params`` is left as it is."""
    if terrain is None:
        return 0.0
    from biped.control.layout import PARAMS

    ground = support_ground(terrain, physics, state)
    params[PARAMS.at.fall_height] = base + ground
    return ground


def flight_allowance(terrain: Terrain | None, gravity: float) -> float:
    """s, how much longer both feet may be off uneven ground before Robot Falling's airborne test fires.

    On the plane (None, or a flat Terrain) it is 0: the test is the paper's, both feet off the ground
    longer than ``ControllerConfig.max_airborne_time``.  A foot that steps off an edge ``h`` high,
    though, is in free fall for up to sqrt(2 h / g) before it can land, and a walker whose
    trailing toe has already left the ground is then briefly off both: on +-1 cm rough ground
    (edges up to 2 cm, 64 ms) the referee's walks of robust-brake with the swing-foot clearance had
    flights of 39-48 ms, after which they walked on to 120 s
    (docs/explanation/research/rough.md, section 14).  So on uneven ground the limit grows by the free-fall
    time over :attr:`Terrain.largest_edge`; ``gravity`` is the robot's (m/s^2).  Every episode
    runtime adds it (biped.simulate, the viewer's LiveEpisode, the environments' GaitTask), as
    they raise the fall height by :func:`support_ground`; a terrain with ``edge_free_fall`` false
    has none (the experiments learned before it existed pin that, so they learn as they did).
    """
    if terrain is None or terrain.is_flat or not terrain.edge_free_fall:
        return 0.0
    return math.sqrt(2.0 * terrain.largest_edge / gravity)


def terrain_of(info: Mapping[str, Any] | None) -> Terrain | None:
    """The terrain a trajectory was walked on, from its ``info["terrain"]`` (None: the plane, also
    for a record from before terrain existed)."""
    table = (info or {}).get("terrain")
    return None if table is None else check_terrain(Terrain.from_mapping(table, source="the trajectory's info"))


def profile(terrain: Terrain | None, x_min: float, x_max: float) -> tuple[np.ndarray, np.ndarray]:
    """The ground's outline from ``x_min`` to ``x_max`` (m) as a polyline ``(x, z)`` with vertical
    edges, for drawing (the plane: one flat segment at 0)."""
    if terrain is None:
        return np.array([x_min, x_max]), np.zeros(2)
    edges = terrain.edges()
    inside = edges[(edges > x_min) & (edges < x_max)]
    starts = np.concatenate([[x_min], inside])
    ends = np.concatenate([inside, [x_max]])
    heights = terrain.height(starts)
    xs = np.column_stack([starts, ends]).ravel()
    zs = np.repeat(heights, 2)
    return xs, zs
