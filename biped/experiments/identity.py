"""What defines a score, as part of a run's identity: the source of the modules that compute it.

A run's journal mixes nothing: every evaluation in it was scored by the same
code.  The version number cannot say so (it stays the same across many
commits), so a run also stores a SHA-256 digest of the source file of each
module in :data:`SCORE_MODULES`: the criteria, the task, the episode runtime
and its kernel, the controller's laws and tick, and the objective that
combines episodes.  ``biped learn --resume`` after any of them changed
refuses with one line naming the changed module(s), instead of continuing a
run whose old and new scores would not be comparable.

Modules are found with :func:`importlib.util.find_spec`, without importing
them (computing a digest costs no numba compilation); a module of the tuple
that does not exist in this version is left out, so adding one later changes
the identity exactly as a change of the score does.
"""

from __future__ import annotations

import hashlib
import importlib.util
from typing import Mapping

#: The modules whose source defines what an evaluation scores, in the order of the pipeline.
SCORE_MODULES = (
    "biped.criteria",
    "biped.task",
    "biped.sim.simulate",
    "biped.sim.runtime",
    "biped.sim.axes",
    "biped.sim.kernel",
    "biped.control.laws",
    "biped.control.tick",
    "biped.control.events",
    "biped.evaluate.objective",
)


def _source_files(name: str) -> list[str]:
    """The source files of module ``name``: one for a module, every ``.py`` of a package; [] if absent."""
    try:
        spec = importlib.util.find_spec(name)
    except (ImportError, ValueError):
        return []
    if spec is None or spec.origin is None or not spec.has_location:
        return []
    if spec.submodule_search_locations:  # a package (biped/criteria/ one day): all of it
        from pathlib import Path

        return sorted(str(p) for root in spec.submodule_search_locations for p in Path(root).rglob("*.py"))
    return [spec.origin]


def score_digests(modules: tuple[str, ...] = SCORE_MODULES) -> dict[str, str]:
    """Module name -> SHA-256 of its source, for each module of ``modules`` that exists."""
    out = {}
    for name in modules:
        files = _source_files(name)
        if not files:
            continue
        h = hashlib.sha256()
        for path in files:
            with open(path, "rb") as stream:
                h.update(stream.read())
            h.update(b"\x00")
        out[name] = h.hexdigest()
    return out


def changed_modules(stored: Mapping[str, str], current: Mapping[str, str]) -> list[str]:
    """The modules whose digest differs, or that appear in only one of the two, sorted."""
    return sorted(name for name in set(stored) | set(current) if stored.get(name) != current.get(name))
