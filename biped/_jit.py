"""Optional compilation of the per-tick code with numba.

``@jitable`` marks a plain function (numbers and arrays in, numbers out) that
the compiled episode kernel (:mod:`biped.sim.kernel`) calls.  Called from
Python it stays an ordinary Python function; called from compiled code
numba compiles it in place.  Without numba (or with ``BIPED_NO_JIT=1``)
everything runs as plain Python and gives the same numbers, only slower.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path
from typing import Callable, TypeVar

F = TypeVar("F", bound=Callable)

try:  # pragma: no branch
    if os.environ.get("BIPED_NO_JIT"):
        raise ImportError("disabled by BIPED_NO_JIT")
    import numba
    from numba.extending import register_jitable

    HAVE_NUMBA = True
except ImportError:  # numba missing or disabled: plain Python everywhere
    numba = None
    HAVE_NUMBA = False


def jitable(fn: F) -> F:
    """Lets compiled code call ``fn``; a no-op for Python callers."""
    return register_jitable(fn) if HAVE_NUMBA else fn


# The files whose functions the compiled kernel inlines.  numba's own cache
# only notices changes to the file of the function it compiles, so the cache
# lives in a folder named after a hash of all of them (and of numba's
# version): editing a control law recompiles instead of running stale code.
_SOURCES = ("_jit.py", "control/laws.py", "control/events.py", "control/fsm.py", "control/tick.py",
            "robot/physics.py", "sim/kernel.py")  # fmt: skip


def cache_dir() -> Path | None:
    """Where compiled kernels are kept: ``$BIPED_CACHE_DIR`` or ``~/.cache/biped``, then a
    subfolder per source hash; None if no such folder can be written."""
    package = Path(__file__).resolve().parent
    digest = hashlib.sha256(numba.__version__.encode() if HAVE_NUMBA else b"")
    for name in _SOURCES:
        digest.update((package / name).read_bytes())
    root = os.environ.get("BIPED_CACHE_DIR") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache"), "biped"
    )
    folder = Path(root) / f"numba-{digest.hexdigest()[:16]}"
    try:
        folder.mkdir(parents=True, exist_ok=True)
        probe = folder / f".probe-{os.getpid()}"
        probe.write_text("")
        probe.unlink()
    except OSError:
        return None
    return folder


def compiled(fn: F) -> F:
    """``fn`` compiled with numba (cached on disk when possible), or ``fn`` itself without numba.

    Compiling takes a few seconds, once per source version; every later
    process loads the cached machine code in a fraction of a second.
    """
    if not HAVE_NUMBA:
        return fn
    folder = cache_dir()
    if folder is None:
        return numba.njit(nogil=True)(fn)
    previous = numba.config.CACHE_DIR
    numba.config.CACHE_DIR = str(folder)  # read when the dispatcher picks its cache locator
    try:
        return numba.njit(cache=True, nogil=True)(fn)
    finally:
        numba.config.CACHE_DIR = previous
