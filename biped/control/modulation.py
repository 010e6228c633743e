"""Modulators: step-level (or tick-level) changes of the controller's parameters during an episode.

The compiled tick (:mod:`biped.control.tick`, :mod:`biped.sim.kernel`) reads
its parameters each tick from one float array, ``params`` (layout
:data:`biped.control.layout.PARAMS`: the 13 gains, then the controller's
fixed constants).  A *modulator* changes entries of that array in place
between ticks, from Python, so that nothing of it enters the compiled code:
step-to-step feedback from the limit cycle (:mod:`biped.control.step_feedback`)
moves the gait angle at every support exchange, a commanded speed moves the
setpoints over time.

The episode loops (:func:`biped.simulate`, the viewer's
:class:`~biped.viewer.episode.LiveEpisode`) call, with ``params`` the array
the next tick reads:

* ``reset(params0)`` once before the first tick (``params0`` a read-only
  copy of the nominal parameters);
* ``at_exchange(section, params)`` at the first tick after every support
  exchange, before that tick runs: ``section`` is the Poincaré-section point
  of that instant, shape (22,), in the physical units and order of
  :data:`biped.sim.section.COORDINATES` (support/swing terms; the 17
  mechanical coordinates, then the controller's filtered forces and
  integrals; ``hip_z`` is the hip's height above the floor under the
  support ankle, so on floor steps and rough ground it is the plane's);
* ``at_tick(tick, time, params)`` before every tick (``tick`` counts from 0
  in this episode, ``time`` in s is the tick's start), after ``at_exchange``
  on an exchange tick.

Several modulators compose: :func:`chain` applies them in order.  So that
the order does not matter where two move the same entry, a modulator adds
its change to whatever is there and takes back its own previous change
(:class:`OffsetModulator` keeps that account): the entry is the nominal
value plus the sum of every modulator's current offset.  With no modulator
(:func:`chain` of nothing is ``None``) the loops skip every call, so the
episode is bit for bit what it was before modulators existed.

Modulators are plain objects with their configuration as attributes, so they
pickle (to a process pool) with the episode's other arguments.
"""

from __future__ import annotations

from typing import Iterable, Sequence

import numpy as np

from biped.control.layout import PARAMS
from biped.errors import BipedError


class Modulator:
    """Something that adjusts the params array during an episode; this base class changes nothing.

    Subclasses override any of the three hooks (each default does nothing).
    """

    def reset(self, params0: np.ndarray) -> None:
        """Before the episode's first tick; ``params0`` (layout PARAMS) is the nominal array (read-only)."""

    def at_exchange(self, section: np.ndarray, params: np.ndarray) -> None:
        """At the first tick after a support exchange: ``section`` shape (22,), COORDINATES order, SI units."""

    def at_tick(self, tick: int, time: float, params: np.ndarray) -> None:
        """Before tick ``tick`` (from 0), which starts at ``time`` s."""


class OffsetModulator(Modulator):
    """A modulator that moves named PARAMS entries by offsets, keeping account of its own.

    :meth:`apply` sets this modulator's offsets, replacing its previous ones
    (adding the difference to ``params``), so modulators that move the same
    entry add up in any order.

    Args:
      names: the PARAMS entries it moves (e.g. ``("theta_sp2", "kpo")``).
    """

    def __init__(self, names: Sequence[str]):
        self.names = tuple(names)
        self.index = param_indices(self.names)
        self.offset = np.zeros(len(self.names))
        self._under = self._written = None  # the entries without this offset, and as it last wrote them

    def reset(self, params0: np.ndarray) -> None:
        self.offset = np.zeros(len(self.names))
        self._under = np.array(params0[self.index], dtype=float)
        self._written = self._under.copy()

    def apply(self, params: np.ndarray, offset: np.ndarray) -> None:
        """Makes ``offset`` (one value per name, in the params' units) this modulator's current change.

        An entry no other modulator changed since this one last wrote it
        becomes exactly its value underneath plus ``offset`` (so a walk
        restarted at an exchange gets the same bits); one another modulator
        moved keeps that move.
        """
        offset = np.asarray(offset, dtype=float)
        current = np.array(params[self.index], dtype=float)
        if self._under is None:  # apply before any reset: what is there is the value underneath
            self._under, self._written = current.copy(), current.copy()
        moved = current != self._written
        self._under = np.where(moved, current - self.offset, self._under)
        params[self.index] = self._under + offset
        self._written = np.array(params[self.index], dtype=float)
        self.offset = offset.copy()


class Chain(Modulator):
    """Modulators applied in order (what :func:`chain` builds)."""

    def __init__(self, modulators: Sequence[Modulator]):
        self.modulators = tuple(modulators)

    def reset(self, params0: np.ndarray) -> None:
        for m in self.modulators:
            m.reset(params0)

    def at_exchange(self, section: np.ndarray, params: np.ndarray) -> None:
        for m in self.modulators:
            m.at_exchange(section, params)

    def at_tick(self, tick: int, time: float, params: np.ndarray) -> None:
        for m in self.modulators:
            m.at_tick(tick, time, params)

    def __repr__(self) -> str:
        return f"Chain({list(self.modulators)!r})"


def chain(*items: Modulator | Iterable[Modulator] | None) -> Chain | None:
    """The modulators among ``items`` (each a modulator, a sequence of them or None) as one, or None if none.

    Raises:
      BipedError: for an item that is not a :class:`Modulator`.
    """
    found: list[Modulator] = []
    for item in items:
        if item is None:
            continue
        if not isinstance(item, (Modulator, Iterable)) or isinstance(item, (str, bytes)):  # 5 was 'int' object is not iterable
            raise BipedError(f"modulators must be a biped.control.modulation.Modulator, a sequence of them or None, "
                             f"got {type(item).__name__} {item!r:.40}")
        for m in (item,) if isinstance(item, Modulator) else item:
            if isinstance(m, Chain):
                found.extend(m.modulators)
            elif isinstance(m, Modulator):
                found.append(m)
            else:
                raise BipedError(
                    f"a modulator must be a biped.control.modulation.Modulator, got {type(m).__name__}"
                )
    return Chain(found) if found else None


def param_indices(names: Sequence[str]) -> np.ndarray:
    """The PARAMS offsets of ``names``, or a BipedError naming the unknown one and the known ones."""
    index = []
    for name in names:
        if name not in PARAMS.names:
            raise BipedError(f"unknown controller parameter {name!r}; the parameters are {', '.join(PARAMS.names)}")
        index.append(getattr(PARAMS.at, name))
    return np.array(index, dtype=np.intp)
