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
import sys
import types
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


def sources(module: str) -> tuple[str, ...]:
    """The source files of every ``biped`` module that ``module`` reaches, sorted.

    A module reaches the modules it imports and those whose functions,
    classes or constants' types it holds (a layout's named tuple of offsets),
    transitively: everything compiled code in ``module`` can call or freeze.
    numba's own cache only notices changes to the file of the function it
    compiles, so compiled kernels are cached in a folder named after a hash of
    these files: editing a control law or a layout recompiles instead of
    running stale code.  (Constants imported by value, a plain tuple say, are
    found through their module: import the module, ``gains.NAMES``.)
    """
    files, seen, todo = set(), set(), [module]
    while todo:
        name = todo.pop()
        if name in seen or not name.startswith("biped."):
            continue
        seen.add(name)
        mod = sys.modules.get(name)
        if mod is None or not getattr(mod, "__file__", None):
            continue
        files.add(str(Path(mod.__file__).resolve()))
        for value in vars(mod).values():
            dep = value.__name__ if isinstance(value, types.ModuleType) else getattr(value, "__module__", None)
            if isinstance(dep, str) and dep not in seen:
                todo.append(dep)
    return tuple(sorted(files))


def cache_dir(module: str = "biped.sim.kernel") -> Path | None:
    """Where the compiled code of ``module`` is kept: ``$BIPED_CACHE_DIR`` or ``~/.cache/biped``,
    then a subfolder per hash of :func:`sources`; None if no such folder can be written."""
    digest = hashlib.sha256(numba.__version__.encode() if HAVE_NUMBA else b"")
    package = Path(__file__).resolve().parent
    for name in sources(module):
        path = Path(name)
        digest.update(str(path.relative_to(package) if path.is_relative_to(package) else path).encode())
        digest.update(path.read_bytes())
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


_warned: set[str] = set()  # the cache folders already warned about in this process


def _warn_once(folder: str, what: str, error: BaseException) -> None:
    """One line on stderr per cache folder and process (none in worker processes: their parent warns)."""
    import multiprocessing

    if folder in _warned or multiprocessing.parent_process() is not None:
        return
    _warned.add(folder)
    detail = str(error).splitlines()[0][:120] if str(error).strip() else ""
    print(
        f"biped: warning: the compiled-code cache in {folder} could not be {what} "
        f"({type(error).__name__}{': ' + detail if detail else ''}); compiling anew (a few seconds)",
        file=sys.stderr,
    )


def _resilient(cache_class: type) -> type:
    """A subclass of numba's per-function cache whose unreadable entries are a cache miss.

    numba loads an index (``.nbi``) and a data file (``.nbc``) with pickle and
    lets any failure through, so one corrupt file (random bytes, a truncated
    write, an emptied file) broke every simulation until it was deleted by
    hand.  Here a failed load empties the index (numba's ``flush``) and
    reports a miss: the function is compiled again and its entry rewritten.
    A failed save leaves the cache as it is and the compiled code in use.
    """

    class ResilientCache(cache_class):
        def load_overload(self, sig, target_context):
            try:
                return super().load_overload(sig, target_context)
            except Exception as error:  # UnpicklingError, EOFError, ValueError, a bad object file ...
                _warn_once(str(self.cache_path), "read", error)
                try:
                    self.flush()
                except Exception:  # an unwritable folder: the save below fails quietly too
                    pass
                return None

        def save_overload(self, sig, data):
            try:
                super().save_overload(sig, data)
            except Exception as error:
                _warn_once(str(self.cache_path), "written", error)

    ResilientCache.__name__ = ResilientCache.__qualname__ = f"Resilient{cache_class.__name__}"
    return ResilientCache


def compiled(fn: F) -> F:
    """``fn`` compiled with numba (cached on disk when possible), or ``fn`` itself without numba.

    Compiling takes a few seconds, once per source version; every later
    process loads the cached machine code in a fraction of a second.  A
    corrupt cache entry is compiled anew, with one warning line
    (:func:`_resilient`), never an error.
    """
    if not HAVE_NUMBA:
        return fn
    folder = cache_dir(fn.__module__)
    if folder is None:
        return numba.njit(nogil=True)(fn)
    previous = numba.config.CACHE_DIR
    numba.config.CACHE_DIR = str(folder)  # read when the dispatcher picks its cache locator
    try:
        dispatcher = numba.njit(cache=True, nogil=True)(fn)
    finally:
        numba.config.CACHE_DIR = previous
    cache = getattr(dispatcher, "_cache", None)  # numba's FunctionCache (numba is pinned; tests/test_jit.py checks it)
    if cache is not None and hasattr(cache, "load_overload"):
        cache.__class__ = _resilient(type(cache))
    return _held(dispatcher)


def _held(dispatcher):
    """``dispatcher`` whose compiling (or loading from the cache) holds SIGINT and SIGTERM back.

    numba compiles through llvmlite, which calls back into Python through
    ctypes (its object-cache hooks); a KeyboardInterrupt raised in such a
    callback is printed as "Exception ignored" with a traceback and
    swallowed, and the command ran on and exited 0 after a Ctrl-C.  Inside
    :func:`biped._signals.hold` the signal waits for the compilation to end
    (a fraction of a second from the cache, a few seconds without) and is
    raised then.  Only a call with new argument types compiles: the calls
    that find their machine code never reach this.
    """
    from biped import _signals

    compile_ = dispatcher.compile

    def compile(sig):
        with _signals.hold():
            return compile_(sig)

    dispatcher.compile = compile  # numba's _compile_for_args calls self.compile
    return dispatcher
