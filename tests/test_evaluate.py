"""The serial and process evaluators (the Ray one is in test_evaluate_ray.py).

The serial loop is the oracle: every evaluator must return exactly its
results, in order, bit for bit.
"""

from __future__ import annotations

import os
import pathlib
import signal
import subprocess
import sys
import textwrap
import time

import pytest

import _evaluate_helpers as helpers
import biped
from biped.errors import BipedError
from biped.evaluate import (
    EVALUATOR_KINDS,
    ProcessEvaluator,
    SerialEvaluator,
    make_evaluator,
)
from biped.evaluate.process import auto_chunksize, chunk_bounds

TESTS_DIR = pathlib.Path(__file__).resolve().parent
BIPED_ROOT = pathlib.Path(biped.__file__).resolve().parents[1]  # installed or not
ITEMS = list(range(23))  # not a multiple of any chunk size used below


def serial_results(fn, items):
    return [fn(item) for item in items]


def is_alive(pid: int) -> bool:
    """True if ``pid`` runs (a zombie, dead but not yet reaped, is not)."""
    try:
        with open(f"/proc/{pid}/stat") as stat:
            return stat.read().rsplit(")", 1)[1].split()[0] != "Z"
    except FileNotFoundError:
        return False


@pytest.fixture(scope="module")
def pool():
    """One 2-worker pool shared by the tests that only map; it starts in ~0.5 s."""
    with ProcessEvaluator(helpers.pid_after_sleep, workers=2) as evaluator:
        yield evaluator


# ---------------------------------------------------------------- same results


@pytest.mark.parametrize("kind", ["serial", "process"])
def test_results_are_serial_results_in_order(kind):
    expected = serial_results(helpers.rollout, ITEMS)
    with make_evaluator(kind, helpers.rollout, workers=None if kind == "serial" else 2) as ev:
        assert ev.map(ITEMS) == expected  # == on floats: bit-identical
        assert ev.map(ITEMS[::-1]) == expected[::-1]
        assert ev.map([]) == []


@pytest.mark.parametrize("chunksize", [1, 4, 100])
def test_any_chunksize_gives_serial_results(chunksize):
    expected = serial_results(helpers.rollout, ITEMS)
    with ProcessEvaluator(helpers.rollout, workers=2, chunksize=chunksize) as ev:
        assert ev.map(ITEMS) == expected


@pytest.mark.parametrize("n_items, chunksize", [(0, 3), (1, 3), (7, 3), (9, 3), (5, 1)])
def test_chunks_cover_every_index_once_in_order(n_items, chunksize):
    bounds = chunk_bounds(n_items, chunksize)
    covered = [i for start, stop in bounds for i in range(start, stop)]
    assert covered == list(range(n_items))
    assert all(0 < stop - start <= chunksize for start, stop in bounds)


def test_auto_chunksize_balances_first_then_bounds_chunk_time():
    # Nothing measured yet: 4 chunks per worker.
    assert auto_chunksize(16, 2) == 2
    assert auto_chunksize(1000, 2) == 125
    assert auto_chunksize(3, 2) == 1
    # Simulations (~80 ms each) travel one at a time ...
    assert auto_chunksize(1000, 2, seconds_per_item=0.08) == 1
    # ... cheap items in chunks of ~10 ms, never fewer than 4 per worker.
    assert auto_chunksize(100_000, 2, seconds_per_item=1e-6) == 10_000
    assert auto_chunksize(1000, 2, seconds_per_item=1e-6) == 125


def test_map_takes_any_iterable():
    with SerialEvaluator(helpers.cheap) as ev:
        assert ev.map(i for i in range(3)) == [1, 2, 3]


# ----------------------------------------------------------- the process pool


def test_pool_runs_on_two_worker_processes(pool):
    results = pool.map(range(8))
    assert [item for item, _ in results] == list(range(8))
    pids = {pid for _, pid in results}
    assert len(pids) == 2
    assert os.getpid() not in pids


def test_pool_is_reused_across_maps(pool):
    first = {pid for _, pid in pool.map(range(8))}
    second = {pid for _, pid in pool.map(range(8))}
    assert first == second
    assert all(is_alive(pid) for pid in first)


def test_workers_default_to_every_core():
    assert ProcessEvaluator(helpers.cheap).workers == len(os.sched_getaffinity(0))
    assert make_evaluator("process", helpers.cheap, workers=3).workers == 3


def test_workers_stop_when_the_block_ends():
    with ProcessEvaluator(helpers.pid_after_sleep, workers=2) as ev:
        pids = {pid for _, pid in ev.map(range(4))}
    deadline = time.monotonic() + 5.0
    while any(is_alive(pid) for pid in pids) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not any(is_alive(pid) for pid in pids)


# ----------------------------------------------------------------- exceptions


@pytest.mark.parametrize("kind", ["serial", "process"])
def test_exception_in_fn_reaches_caller_as_its_type(kind):
    with make_evaluator(kind, helpers.fail_on_three, workers=None if kind == "serial" else 2) as ev:
        with pytest.raises(helpers.ItemError, match="item 3 is bad"):
            ev.map(range(10))
        # The evaluator survives its fn's failure.
        assert ev.map([0, 1, 2]) == [0, 1, 4]


@pytest.mark.slow
def test_dead_worker_is_replaced_and_map_completes(tmp_path):
    marker = tmp_path / "died"
    fn = helpers.DieOnce(marker, victim=5)
    with ProcessEvaluator(fn, workers=2, chunksize=2) as ev:
        assert ev.map(ITEMS) == serial_results(helpers.rollout, ITEMS)
        assert marker.exists()  # it did die once
        assert ev.map(ITEMS) == serial_results(helpers.rollout, ITEMS)


@pytest.mark.slow
def test_worker_that_always_dies_raises_runtime_error():
    with ProcessEvaluator(helpers.always_die, workers=2) as ev:
        # the other worker may exit otherwise as the broken pool shuts down: SIGKILL is among the causes, or
        # 255, what multiprocessing.popen_forkserver reports when a worker's status can no longer be read from
        # the forkserver (seen once in a CI run, 2026-12-21, as the only cause given)
        with pytest.raises(RuntimeError, match=r"died \([^)]*(SIGKILL|exit code 255)[^)]*\).*serial evaluator"):
            ev.map(range(4))
    with ProcessEvaluator(helpers.fail_on_three, workers=1) as ev:
        assert ev.map([2]) == [4]


@pytest.mark.slow
def test_evaluator_is_usable_after_workers_died():
    with ProcessEvaluator(helpers.always_die, workers=1) as ev:
        with pytest.raises(RuntimeError):
            ev.map([0])
        with pytest.raises(RuntimeError):
            ev.map([0])  # a fresh pool again, not "the pool is broken"


@pytest.mark.slow
def test_ctrl_c_stops_the_pool_without_hanging(tmp_path):
    script = tmp_path / "interrupted.py"
    script.write_text(
        textwrap.dedent(
            f"""
            import signal
            import sys
            # Ctrl-C as in a terminal: a shell starts background jobs (`cmd &`) with SIGINT ignored,
            # and Python keeps an inherited SIG_IGN, so without this the test hangs when the suite
            # itself runs in the background.
            signal.signal(signal.SIGINT, signal.default_int_handler)
            sys.path[:0] = [{str(TESTS_DIR)!r}, {str(BIPED_ROOT)!r}]
            import _evaluate_helpers as helpers
            from biped.evaluate import ProcessEvaluator

            if __name__ == "__main__":
                with ProcessEvaluator(helpers.sleep_then_pid, workers=2) as ev:
                    print(*sorted(set(ev.map([0.05] * 4))), flush=True)
                    ev.map([60.0] * 8)  # more than the pool's call queue holds: some wait in the pool
            """
        )
    )
    child = subprocess.Popen(
        [sys.executable, str(script)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        busy_pids = [int(pid) for pid in child.stdout.readline().split()]
        assert len(busy_pids) == 2, child.stderr.read()
        time.sleep(0.3)  # let the workers pick up their 60 s items
        started = time.monotonic()
        child.send_signal(signal.SIGINT)
        _, stderr = child.communicate(timeout=20)
        took = time.monotonic() - started
    finally:
        if child.poll() is None:
            child.kill()
            child.wait()
    assert "KeyboardInterrupt" in stderr
    # A cancelled future still waiting in the pool made its manager thread raise when the abort broke it
    # (CPython gh-107219 on Python 3.11): a second traceback under Ctrl-C's.
    assert "InvalidStateError" not in stderr and "Exception in thread" not in stderr, stderr
    assert child.returncode != 0
    assert took < 10.0
    assert not any(is_alive(pid) for pid in busy_pids)


# ------------------------------------------------------------ user mistakes


@pytest.mark.parametrize("kind", ["gpu", "Process", "", "threads"])
def test_unknown_kind_is_a_biped_error(kind):
    with pytest.raises(BipedError, match="choose one of serial, process, ray"):
        make_evaluator(kind, helpers.cheap)


@pytest.mark.parametrize("workers", [0, -1, 2.5, "2", True])
@pytest.mark.parametrize("kind", EVALUATOR_KINDS)
def test_bad_workers_is_a_biped_error(kind, workers):
    with pytest.raises(BipedError, match="workers") as raised:
        make_evaluator(kind, helpers.cheap, workers=workers)
    assert "\n" not in str(raised.value)


def test_options_the_kind_does_not_take_are_reported():
    with pytest.raises(BipedError, match="serial evaluator runs one item"):
        make_evaluator("serial", helpers.cheap, workers=2)
    with pytest.raises(BipedError, match="only applies to the ray evaluator"):
        make_evaluator("process", helpers.cheap, address="127.0.0.1:6379")
    with pytest.raises(BipedError, match="chunksize"):
        ProcessEvaluator(helpers.cheap, chunksize=0)


@pytest.mark.parametrize("command", ["learn", "sweep", "compare", "robustness"])
def test_every_registered_engine_is_an_executor_choice_with_its_help_line(command, capsys):
    """The CLI iterates the registry: its --executor choices and help are the engines' names and summaries."""
    from biped.cli import main
    from biped.evaluate.registry import ENGINES

    with pytest.raises(SystemExit):
        main([command, "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "--executor {" + ",".join(ENGINES) + "}" in text
    for name, engine in ENGINES.items():
        assert engine.name == name and engine.summary and f"{name}: {engine.summary}" in text


def test_ray_kind_without_ray_says_how_to_install(monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)  # makes `import ray` fail
    with pytest.raises(BipedError, match=r"pip install 'biped\[ray\]'"):
        make_evaluator("ray", helpers.cheap)


def test_unpicklable_fn_fails_early_for_the_process_pool():
    with pytest.raises(TypeError, match="cannot be pickled"):
        ProcessEvaluator(lambda item: item)
    with SerialEvaluator(lambda item: item + 1) as ev:  # nothing is pickled
        assert ev.map([1]) == [2]


def test_map_outside_with_block_is_refused():
    ev = SerialEvaluator(helpers.cheap)
    with pytest.raises(RuntimeError, match="use `with"):
        ev.map([1])
    with ev:
        pass
    with pytest.raises(RuntimeError, match="use `with"):
        ev.map([1])
    with pytest.raises(RuntimeError, match="already used"):
        ev.__enter__()


def test_evaluator_arguments_of_an_array_are_one_line():
    # workers=np.zeros((2, 3)) was NumPy's "only integer scalar arrays ..."; kind=array "truth value ... ambiguous";
    # fn=array a message of two lines (its repr) (hostile api3, s14)
    import numpy as np

    from biped.evaluate import SerialEvaluator, make_evaluator

    with pytest.raises(BipedError, match="workers for the serial evaluator must be a whole number"):
        SerialEvaluator(abs, workers=np.zeros((2, 3)))
    with pytest.raises(BipedError, match="unknown evaluator"):
        make_evaluator(np.zeros((2, 3)), abs)
    with pytest.raises(TypeError, match="fn must be callable") as caught:
        SerialEvaluator(np.zeros((2, 3)))
    assert "\n" not in str(caught.value)
    assert SerialEvaluator(abs, workers=np.int64(1)).workers == 1  # a NumPy integer is still a count
