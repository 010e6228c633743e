"""Research scripts imported by the tests that check what they write (a shipped gain set's writer, say)."""

from __future__ import annotations

import importlib.util
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def research_module(relative: str):
    """``research/<relative>`` imported as a module of its own name (``research/brake/ship.py`` as
    ``research_brake_ship``): several research folders have a ``ship.py``, and ``import ship`` would get
    whichever came first."""
    path = ROOT / "research" / relative
    name = "research_" + relative.removesuffix(".py").replace("/", "_")
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module
