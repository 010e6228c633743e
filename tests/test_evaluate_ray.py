"""The Ray evaluator: a local instance, a dying worker, a cluster head as the README starts it.

Skipped as a whole where Ray is not installed (it is the optional extra
``biped[ray]``, which CI installs).  About 50 s on 2 cores: one local
instance is shared by the tests of ``TestLocalInstance``, and one head node
with token authentication is started with ``ray start`` for the cluster
recipe.
"""

from __future__ import annotations

import importlib.util
import json
import os
import pathlib
import secrets
import shutil
import socket
import subprocess
import sys
import tempfile
import time

import pytest

import _evaluate_helpers as helpers
import _procs as procs
import biped
from _cli import run_cli
from biped.errors import BipedError
from biped.evaluate import RayEvaluator, make_evaluator

pytestmark = [
    pytest.mark.ray,
    pytest.mark.skipif(
        importlib.util.find_spec("ray") is None,
        reason="Ray is not installed; pip install 'biped[ray]' to run these tests",
    ),
]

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


def _start_head(temp_dir: str, port: int, env: dict[str, str], log_path: pathlib.Path) -> subprocess.Popen:
    """``ray start --head --block`` on 127.0.0.1 with its dashboard off; returns once it is up.

    --block keeps the head's processes children of this one command, so the
    test stops exactly this head by its process id (`ray stop` would stop
    every Ray on the machine, a developer's own included).
    """
    ray_cli = pathlib.Path(sys.executable).with_name("ray")
    with open(log_path, "w") as log:
        head = subprocess.Popen(
            [
                str(ray_cli), "start", "--head", f"--port={port}", "--node-ip-address=127.0.0.1", "--num-cpus=2",
                "--include-dashboard=false", "--disable-usage-stats", f"--temp-dir={temp_dir}", "--block",
            ],
            stdout=log, stderr=subprocess.STDOUT, env=env,
        )  # fmt: skip
    deadline = time.monotonic() + _HEAD_START_TIMEOUT
    while "Ray runtime started" not in log_path.read_text():
        assert head.poll() is None, f"ray start failed:\n{log_path.read_text()}"
        assert time.monotonic() < deadline, f"ray start hung:\n{log_path.read_text()}"
        time.sleep(0.1)
    return head


@pytest.mark.skipif(not procs.HAVE_PROC, reason="checks the head's processes in Linux's /proc")
def test_the_readmes_cluster_recipe_with_token_authentication(tmp_path):
    """The README's recipe: a head with a token, a driver given the token, biped learn --address.

    The head reads the token from a file (RAY_AUTH_TOKEN_PATH), the driver
    from a variable (RAY_AUTH_TOKEN): the two ways the README gives.  HOME is
    a temporary folder, so no ~/.ray/auth_token of the developer is read or
    written.  About 30 s on 2 cores, most of it Ray starting.
    """
    # Ray's socket paths must stay short, so not under pytest's tmp_path.
    temp_dir = tempfile.mkdtemp(prefix="ray", dir="/tmp")
    token = secrets.token_hex(32)
    token_file = tmp_path / "auth_token"
    token_file.write_text(token)
    token_file.chmod(0o600)
    base = {k: v for k, v in os.environ.items() if not k.startswith("RAY_")}
    base.update(ray_test_env(), HOME=str(tmp_path), MPLBACKEND="Agg")
    port = free_port()
    head = _start_head(temp_dir, port, dict(base, RAY_AUTH_MODE="token", RAY_AUTH_TOKEN_PATH=str(token_file)),
                       tmp_path / "ray_start.log")
    started = procs.descendants(head.pid)
    try:
        config = tmp_path / "short.toml"
        config.write_text("[episode]\nduration = 1.0\n")
        learn = ("learn", "--config", config, "--max-evals", "6", "--no-render", "--quiet")
        serial = run_cli(*learn, "--executor", "serial", "--out", tmp_path / "serial")
        assert serial.returncode == 0, serial.stderr
        driver_env = dict(base, RAY_AUTH_MODE="token", RAY_AUTH_TOKEN=token)
        proc = subprocess.run(
            [sys.executable, "-m", "biped", *map(str, learn), "--executor", "ray", "--address", f"127.0.0.1:{port}",
             "--out", str(tmp_path / "cluster")],
            capture_output=True, text=True, env=driver_env, timeout=120,
        )  # fmt: skip
        assert proc.returncode == 0, proc.stderr
        got = json.loads((tmp_path / "cluster" / "best.json").read_text())
        want = json.loads((tmp_path / "serial" / "best.json").read_text())
        assert got["gains"] == want["gains"] and got["fitness"] == want["fitness"]  # bit-identical
        assert head.poll() is None  # the driver disconnected; the cluster is not its to stop
    finally:
        head.terminate()
        try:
            head.wait(timeout=60)
        except subprocess.TimeoutExpired:
            head.kill()
            head.wait()
        left = procs.wait_until_gone(started, within=20.0)
        shutil.rmtree(temp_dir, ignore_errors=True)
    assert not left, f"still running after the head was stopped:\n{left}"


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
