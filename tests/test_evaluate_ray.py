"""The Ray evaluator: a local instance, a dying worker, an explicit head node.

Skipped as a whole where Ray is not installed (it is the optional extra
``biped[ray]``).  About 20 s on 2 cores: one local instance is shared by the
tests of ``TestLocalInstance``, and one head node is started with
``ray start`` for the connection test.
"""

from __future__ import annotations

import importlib.util
import os
import pathlib
import shutil
import socket
import subprocess
import sys
import tempfile
import time

import pytest

import _evaluate_helpers as helpers
import biped
from biped.errors import BipedError
from biped.evaluate import RayEvaluator, make_evaluator

pytestmark = pytest.mark.skipif(
    importlib.util.find_spec("ray") is None,
    reason="Ray is not installed; pip install 'biped[ray]' to run these tests",
)

TESTS_DIR = pathlib.Path(__file__).resolve().parent
BIPED_ROOT = pathlib.Path(biped.__file__).resolve().parents[1]  # installed or not
ITEMS = list(range(12))
_HEAD_START_TIMEOUT = 90.0  # s; `ray start --head` takes ~3 s on 2 cores


def serial_results(fn, items):
    return [fn(item) for item in items]


def free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def ray_test_env() -> dict[str, str]:
    """What Ray (and the processes it starts) need to run these tests.

    Ray workers import fn by module name, and the helpers module is found
    only through pytest's sys.path entry for tests/ (and biped, where it is
    not installed, through the checkout); the raylet and its workers inherit
    PYTHONPATH from the process that starts them.
    """
    paths = (str(TESTS_DIR), str(BIPED_ROOT), os.environ.get("PYTHONPATH", ""))
    pythonpath = os.pathsep.join(p for p in paths if p)
    return {"PYTHONPATH": pythonpath, "RAY_USAGE_STATS_ENABLED": "0"}


@pytest.fixture(scope="class")
def local_ray():
    """A local 2-CPU Ray instance, started (and later stopped) by the evaluator."""
    import ray

    assert not ray.is_initialized()
    with pytest.MonkeyPatch.context() as patch:
        for name, value in ray_test_env().items():
            patch.setenv(name, value)
        with RayEvaluator(helpers.rollout, workers=2) as evaluator:
            yield evaluator
    assert not ray.is_initialized()  # it stopped the Ray it started


class TestLocalInstance:
    def test_maps_like_serial(self, local_ray):
        assert local_ray.owns_ray
        assert local_ray.workers == 2
        expected = serial_results(helpers.rollout, ITEMS)
        assert local_ray.map(ITEMS) == expected  # bit-identical floats
        assert local_ray.map(ITEMS[::-1]) == expected[::-1]
        assert local_ray.map([]) == []

    def test_make_evaluator_reuses_an_existing_session(self, local_ray):
        import ray

        del local_ray  # only its Ray session matters here
        with make_evaluator("ray", helpers.rollout, workers=1) as inner:
            assert not inner.owns_ray
            assert inner.workers == 1  # a cap on items in flight
            assert inner.map(ITEMS) == serial_results(helpers.rollout, ITEMS)
        assert ray.is_initialized()  # left alone: not its session

    def test_exception_in_fn_reaches_caller_as_its_type(self, local_ray):
        del local_ray
        with RayEvaluator(helpers.fail_on_three) as ev:
            with pytest.raises(helpers.ItemError, match="item 3 is bad"):
                ev.map(range(8))
            assert ev.map([0, 1, 2]) == [0, 1, 4]

    def test_killed_worker_is_retried_and_every_result_returned_once(
        self, local_ray, tmp_path
    ):
        del local_ray
        marker = tmp_path / "died"
        with RayEvaluator(helpers.DieOnce(marker, victim=4), max_retries=2) as ev:
            assert ev.map(ITEMS) == serial_results(helpers.rollout, ITEMS)
        assert marker.exists()  # the first attempt at item 4 did die

    def test_worker_that_always_dies_raises_runtime_error(self, local_ray):
        del local_ray
        with RayEvaluator(helpers.always_die, max_retries=0) as ev:
            with pytest.raises(RuntimeError, match=r"could not evaluate items 0\.\.0 of 2"):
                ev.map([0, 1])


def test_connects_to_a_head_started_with_ray_start(tmp_path, monkeypatch):
    import ray

    assert not ray.is_initialized()
    port = free_port()
    env = dict(os.environ, **ray_test_env())
    # Token authentication is Ray's business, tested by Ray; this head lives
    # for seconds, on a test machine.  (See biped/evaluate/ray.py for a real
    # cluster.)  The driver must agree with the head, so set both.
    env["RAY_AUTH_MODE"] = "disabled"
    for name in ("PYTHONPATH", "RAY_USAGE_STATS_ENABLED", "RAY_AUTH_MODE"):
        monkeypatch.setenv(name, env[name])
    # Ray's socket paths must stay short, so not under pytest's tmp_path.
    temp_dir = tempfile.mkdtemp(prefix="ray", dir="/tmp")
    log_path = tmp_path / "ray_start.log"
    ray_cli = pathlib.Path(sys.executable).with_name("ray")
    with open(log_path, "w") as log:
        # --block keeps the head's processes children of this one command,
        # so the test stops exactly this head (`ray stop` would stop every
        # Ray on the machine, a developer's own included).
        head = subprocess.Popen(
            [
                str(ray_cli), "start", "--head", f"--port={port}", "--num-cpus=2",
                "--include-dashboard=false", "--disable-usage-stats",
                f"--temp-dir={temp_dir}", "--block",
            ],
            stdout=log,
            stderr=subprocess.STDOUT,
            env=env,
        )
    try:
        deadline = time.monotonic() + _HEAD_START_TIMEOUT
        while "Ray runtime started" not in log_path.read_text():
            assert head.poll() is None, f"ray start failed:\n{log_path.read_text()}"
            assert time.monotonic() < deadline, f"ray start hung:\n{log_path.read_text()}"
            time.sleep(0.1)

        with RayEvaluator(helpers.rollout, address=f"127.0.0.1:{port}") as ev:
            assert ev.owns_ray
            assert ev.workers == 2  # every CPU of the cluster
            assert ev.map(ITEMS) == serial_results(helpers.rollout, ITEMS)
        assert not ray.is_initialized()  # disconnected ...
        assert head.poll() is None  # ... but the cluster is not ours to stop
    finally:
        head.terminate()
        try:
            head.wait(timeout=60)
        except subprocess.TimeoutExpired:
            head.kill()
            head.wait()
        shutil.rmtree(temp_dir, ignore_errors=True)


def test_nothing_listening_at_address_is_a_quick_biped_error():
    port = free_port()  # closed again: connections are refused
    started = time.monotonic()
    with pytest.raises(BipedError, match=f"nothing answers at Ray address '127.0.0.1:{port}'"):
        with RayEvaluator(helpers.rollout, address=f"127.0.0.1:{port}"):
            pass
    assert time.monotonic() - started < 10.0


@pytest.mark.parametrize("address", ["head", "127.0.0.1:port", ""])
def test_malformed_address_is_a_biped_error(address):
    with pytest.raises(BipedError, match="Ray address"):
        with RayEvaluator(helpers.rollout, address=address):
            pass


@pytest.mark.skipif(
    importlib.util.find_spec("grpc") is not None, reason="Ray Client is installed here"
)
def test_ray_client_address_without_ray_client_says_how_to_install():
    with pytest.raises(BipedError, match=r"pip install 'ray\[client\]"):
        with RayEvaluator(helpers.rollout, address="ray://127.0.0.1:10001"):
            pass
