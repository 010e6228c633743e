"""Step-to-step feedback from the limit cycle: offsets of a few parameters at every support exchange.

Beyond the paper.  The paper's controller holds its 13 gains fixed; a walk
pushed off its limit cycle returns (or not) by the cycle's own stability.
Here, at the first control tick after every support exchange (the walk's
Poincaré section, :mod:`biped.sim.section`), the section point ``x`` is
compared with the cycle's fixed point ``x*`` and a few controller
parameters (``params``, names of :data:`biped.control.layout.PARAMS`, e.g.
the gait angle ``theta_sp2``) are moved for the step that follows by

    u = clip(-gain (x - x*), -limit, limit)

and held there until the next exchange recomputes them.  ``gain``, ``x*``
and the coordinates are designed once, from the gain set's own limit cycle
(a discrete LQR on the return map's Jacobians in the state and in the
parameters: :mod:`biped.experiments.step_feedback`, ``biped analyze --design-step-feedback``),
and shipped in the gain set's ``controller.step_feedback`` table, so nothing
is estimated while walking.  ``limit`` bounds every offset, so that a large
error (a hard push) cannot move a parameter further than the design was
measured for.

The table (:class:`StepFeedbackConfig`, ``[controller.step_feedback]``):

==============  ============================================================
key             meaning
==============  ============================================================
params          the parameters moved (PARAMS names), m of them
coordinates     the section coordinates fed back (``biped.sim.section.COORDINATES``
                names), n of them
fixed_point     x*, n values, in each coordinate's SI unit (m, rad, m/s, rad/s, N, rad s)
gain            m rows of n values: each parameter's unit per coordinate's unit
limit           m values > 0, each parameter's largest offset, in its unit
==============  ============================================================
"""

from __future__ import annotations

import dataclasses
from typing import Any, Mapping, Sequence

import numpy as np

from biped.control.modulation import OffsetModulator, param_indices
from biped.errors import BipedError, check_finite_number

KEYS = ("params", "coordinates", "fixed_point", "gain", "limit")


def _names(value: Any, key: str, source: str) -> tuple[str, ...]:
    if isinstance(value, str) or not isinstance(value, Sequence) or not value or not all(isinstance(v, str) for v in value):
        raise BipedError(f"{source}.{key} must be a non-empty list of names, got {value!r:.80}")
    if len(set(value)) != len(value):
        raise BipedError(f"{source}.{key} names an entry twice: {list(value)!r:.80}")
    return tuple(value)


def _numbers(value: Any, key: str, size: int, source: str) -> tuple[float, ...]:
    if isinstance(value, str) or not isinstance(value, Sequence) or len(value) != size:
        raise BipedError(f"{source}.{key} must be a list of {size} numbers, got {value!r:.80}")
    return tuple(check_finite_number(v, f"{source}.{key}[{i}]") for i, v in enumerate(value))


@dataclasses.dataclass(frozen=True)
class StepFeedbackConfig:
    """The step-to-step feedback's design (see the module doc for each key's meaning and unit).

    Raises:
      BipedError: one line naming the key and the fix, for any bad entry.
    """

    params: tuple[str, ...]
    coordinates: tuple[str, ...]
    fixed_point: tuple[float, ...]
    gain: tuple[tuple[float, ...], ...]
    limit: tuple[float, ...]

    @classmethod
    def from_mapping(cls, mapping: Mapping[str, Any], *, source: str = "controller.step_feedback") -> "StepFeedbackConfig":
        """Builds the design from a ``step_feedback`` table; a bad or missing key is a BipedError naming the key as ``source.key``."""
        if not isinstance(mapping, Mapping):
            raise BipedError(f"{source} must be a table with keys {', '.join(KEYS)}, got {mapping!r:.80}")
        unknown = sorted(set(mapping) - set(KEYS))
        if unknown:
            raise BipedError(f"unknown {source} key {unknown[0]!r}; known: {', '.join(KEYS)}")
        missing = [k for k in KEYS if k not in mapping]
        if missing:
            raise BipedError(f"{source} needs the key {missing[0]!r} (it has {', '.join(mapping) or 'none'}); "
                             "`biped analyze --design-step-feedback FILE.json` writes a complete table")  # fmt: skip
        params = _names(mapping["params"], "params", source)
        try:
            param_indices(params)
        except BipedError as exc:
            raise BipedError(f"{source}.params: {exc}") from None
        coordinates = _names(mapping["coordinates"], "coordinates", source)
        m, n = len(params), len(coordinates)
        rows = mapping["gain"]
        if isinstance(rows, str) or not isinstance(rows, Sequence) or len(rows) != m:
            raise BipedError(f"{source}.gain must be {m} rows (one per parameter) of {n} numbers, "
                             f"got {rows!r:.80}")  # fmt: skip
        gain = tuple(_numbers(row, f"gain[{i}]", n, source) for i, row in enumerate(rows))
        limit = _numbers(mapping["limit"], "limit", m, source)
        if any(v <= 0 for v in limit):
            raise BipedError(f"every {source}.limit must be > 0 (a parameter's largest offset), got {list(limit)}")
        return cls(params, coordinates, _numbers(mapping["fixed_point"], "fixed_point", n, source), gain, limit)

    def to_dict(self) -> dict[str, Any]:
        """The table, as ``[controller.step_feedback]`` and a gain set's JSON take it."""
        return {
            "params": list(self.params),
            "coordinates": list(self.coordinates),
            "fixed_point": list(self.fixed_point),
            "gain": [list(row) for row in self.gain],
            "limit": list(self.limit),
        }

    def offset(self, point: np.ndarray) -> np.ndarray:
        """The parameters' offsets for section coordinates ``point`` (n,): ``clip(-gain (x - x*), -limit, limit)``."""
        u = -np.asarray(self.gain) @ (np.asarray(point, dtype=float) - np.asarray(self.fixed_point))
        return np.clip(u, -np.asarray(self.limit), np.asarray(self.limit))


class StepFeedback(OffsetModulator):
    """The modulator of a :class:`StepFeedbackConfig`: at every exchange, the offsets of its section point.

    Args:
      config: the design.
      index: where each of ``config.coordinates`` sits in the section point
        the episode loop passes (``biped.sim.section.step_feedback`` maps the names).
    """

    def __init__(self, config: StepFeedbackConfig, index: Sequence[int]):
        super().__init__(config.params)
        self.config = config
        self.coordinate_index = np.asarray(index, dtype=np.intp)
        if self.coordinate_index.shape != (len(config.coordinates),):
            raise BipedError(f"step feedback: {len(config.coordinates)} coordinates need as many indices, "
                             f"got {self.coordinate_index.shape}")  # fmt: skip

    def at_exchange(self, section: np.ndarray, params: np.ndarray) -> None:
        self.apply(params, self.config.offset(section[self.coordinate_index]))
