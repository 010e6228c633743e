"""biped._jit: a corrupt numba cache (random bytes, truncated, emptied) is compiled anew, never an error."""

import os
import random
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from biped import _jit

pytestmark = [
    pytest.mark.slow,  # each test compiles the kernel anew in a fresh process
    pytest.mark.skipif(not _jit.HAVE_NUMBA, reason="numba is missing or disabled: nothing is cached"),
]

# A module with one compiled function, as biped.sim.kernel has: compiling it takes about a second.
_MODULE = textwrap.dedent(
    """
    from biped._jit import compiled

    @compiled
    def triangle(n):
        total = 0
        for i in range(n + 1):
            total += i
        return total
    """
)
_RUN = "import sys; sys.path.insert(0, sys.argv[1]); import tinykernel; print(tinykernel.triangle(100))"


def _run(folder: Path, cache: Path, code: str = _RUN) -> subprocess.CompletedProcess:
    env = {**os.environ, "BIPED_CACHE_DIR": str(cache)}
    env.pop("BIPED_NO_JIT", None)
    return subprocess.run([sys.executable, "-c", code, str(folder)], capture_output=True, text=True, env=env, timeout=600)


def _cache_files(cache: Path) -> list[Path]:
    return sorted(p for p in cache.rglob("*") if p.suffix in (".nbi", ".nbc"))


def _corrupt(path: Path, how: str) -> None:
    data = path.read_bytes()
    if how == "random bytes":
        # Seeded, and led by 0xff (no pickle opcode): os.urandom's bytes now and then began with a short valid
        # pickle, which numba reads as an index of another version and drops silently, with no warning to test.
        path.write_bytes(b"\xff" + random.Random(len(data)).randbytes(max(len(data), 64) - 1))
    elif how == "truncated":
        path.write_bytes(data[: len(data) // 2])
    else:
        path.write_bytes(b"")


@pytest.fixture
def cached(tmp_path):
    """A folder with the tiny kernel module and a cache that holds its compiled code."""
    (tmp_path / "tinykernel.py").write_text(_MODULE)
    cache = tmp_path / "cache"
    first = _run(tmp_path, cache)
    assert first.returncode == 0 and first.stdout.split() == ["5050"] and first.stderr == "", first.stderr
    files = _cache_files(cache)
    assert {p.suffix for p in files} == {".nbi", ".nbc"}
    return tmp_path, cache, files


@pytest.mark.parametrize("how", ["random bytes", "truncated", "empty"])
@pytest.mark.parametrize("which", [".nbi", ".nbc"])
def test_a_corrupt_cache_entry_is_compiled_anew_with_one_warning_line(cached, how, which):
    folder, cache, files = cached
    for path in files:
        if path.suffix == which:
            _corrupt(path, how)
    run = _run(folder, cache)
    assert run.returncode == 0 and run.stdout.split() == ["5050"], run.stderr
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("biped: warning: the compiled-code cache in ")
    assert "compiling anew" in lines[0] and "Traceback" not in run.stderr
    again = _run(folder, cache)  # the entry was rewritten: the next process loads it quietly
    assert again.returncode == 0 and again.stdout.split() == ["5050"] and again.stderr == ""


def test_a_sound_cache_is_loaded_not_compiled_again(cached):
    folder, cache, files = cached
    stamps = {p: p.stat().st_mtime_ns for p in files}
    run = _run(folder, cache)
    assert run.returncode == 0 and run.stderr == ""
    assert {p: p.stat().st_mtime_ns for p in files} == stamps


def test_the_dispatchers_cache_is_the_resilient_one():
    """Pins numba's internals that _jit relies on (numba is pinned in pyproject)."""
    from biped.sim import kernel

    cache = kernel.episode_tick._cache
    assert type(cache).__name__ == "ResilientFunctionCache" and hasattr(cache, "flush")


_SIMULATE = "import sys, biped; t = biped.simulate('walker', duration=0.3); print(len(t.time))"


def test_a_simulation_survives_a_truncated_kernel_cache(tmp_path):
    """The real kernel: its cached code truncated, a walk still runs (one compile, some seconds)."""
    import shutil

    cache = tmp_path / "cache"
    ours = _jit.cache_dir()  # this process's compiled kernel, if any: copied, so only the rebuild compiles
    if ours is not None and any(ours.rglob("*.nbi")):
        shutil.copytree(ours, cache / ours.name)
    first = _run(tmp_path, cache, _SIMULATE)
    assert first.returncode == 0, first.stderr[-2000:]
    for path in _cache_files(cache):
        _corrupt(path, "truncated")
    run = _run(tmp_path, cache, _SIMULATE)
    assert run.returncode == 0 and run.stdout.split() == first.stdout.split(), run.stderr[-2000:]
    assert len(run.stderr.strip().splitlines()) == 1 and "compiling anew" in run.stderr


_SIGNAL_DURING_COMPILE = textwrap.dedent(
    """
    import signal, sys
    sys.path.insert(0, sys.argv[1])
    from numba.core import event
    from biped import _signals
    import tinykernel

    def handler(signum, frame):  # as biped.cli's: a held signal waits, any other interrupts
        if not _signals.defer(signum):
            raise KeyboardInterrupt

    signal.signal(signal.SIGINT, handler)

    class Interrupt(event.Listener):  # Ctrl-C arrives while numba compiles
        def on_start(self, ev):
            signal.raise_signal(signal.SIGINT)
        def on_end(self, ev):
            pass

    event.register("numba:compile", Interrupt())
    try:
        tinykernel.triangle(100)
    except KeyboardInterrupt:
        print("interrupted after compiling:", len(tinykernel.triangle.overloads))
    """
)


def test_a_signal_while_numba_compiles_waits_for_the_compilation_then_interrupts(tmp_path):
    # An interrupt inside numba's compilation could land in llvmlite's ctypes callbacks, which print
    # it as "Exception ignored" and swallow it: the command ran on and exited 0 after Ctrl-C.
    (tmp_path / "tinykernel.py").write_text(_MODULE)
    run = _run(tmp_path, tmp_path / "cache", _SIGNAL_DURING_COMPILE)
    assert run.returncode == 0, run.stderr
    assert run.stdout.split() == ["interrupted", "after", "compiling:", "1"], run.stdout
    assert "Exception ignored" not in run.stderr and "Traceback" not in run.stderr, run.stderr
