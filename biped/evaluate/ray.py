"""Ray: evaluate on a local Ray instance, or on a cluster of machines.

With no address a private local instance (every core, no dashboard); with one, a
cluster that authenticates with a token (``RAY_AUTH_MODE=token``; the recipe is in the
README and ``docs/explanation/engines.md``).  ``fn`` is shipped once, each item is one task of one CPU,
a task whose worker dies is retried, exceptions from ``fn`` are not, and results equal
the serial ones bit for bit.  The real ``ray`` is imported lazily, by absolute name.
"""

from __future__ import annotations

import importlib
import importlib.util
import logging
import os
import socket
from typing import Any, Callable, Sequence

from biped.errors import BipedError
from biped.evaluate.base import Evaluator, check_local_workers, check_picklable, check_workers, cpu_count
from biped.evaluate.process import auto_chunksize, chunk_bounds

#: Ray's own default: how often a task whose worker died is run again.
DEFAULT_MAX_RETRIES = 3

_CONNECT_CHECK_TIMEOUT = 5.0  # s, for the quick "is anything listening" test


def import_ray() -> Any:
    """Imports Ray quietly, or raises BipedError saying how to install it."""
    # Usage statistics would try to phone home (CI has no network).
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
    try:
        return importlib.import_module("ray")
    except ImportError:
        raise BipedError(
            "the ray evaluator needs Ray, which is not installed; "
            "pip install 'biped[ray]' (or choose --executor process)"
        ) from None


def _call(fn: Callable[[Any], Any], items: list[Any]) -> list[Any]:
    """The task body: one chunk of items, in order (Ray resolves the reference to fn first)."""
    return [fn(item) for item in items]


def _parse_address(address: Any) -> tuple[str, int] | None:
    """Checks a Ray address; returns its (host, port) if it names a port.

    Raises:
      BipedError: if ``address`` is not "auto", ``[ray://]host:port`` or
        ``ray://host``.
    """
    if not isinstance(address, str) or not address.strip():
        raise BipedError(f"Ray address must be text like 127.0.0.1:6379, got {address!r}")
    address = address.strip()
    if address == "auto":
        return None
    host, sep, port = address.removeprefix("ray://").rpartition(":")
    if sep and host and port.isdigit():
        return host.strip("[]"), int(port)  # [::1]:6379 is IPv6 host ::1
    if address.startswith("ray://") and not sep:
        return None  # Ray Client's default port
    raise BipedError(
        f"Ray address {address!r} is not host:port; give e.g. 127.0.0.1:6379, "
        "auto, or ray://HEAD:10001"
    )


def _check_reachable(address: str, host: str, port: int) -> None:
    """Fails in seconds, not Ray's ~40 s, when nothing listens at ``address``.

    Raises:
      BipedError: if a TCP connection to ``host:port`` is refused or times out.
    """
    try:
        with socket.create_connection((host, port), _CONNECT_CHECK_TIMEOUT):
            pass
    except OSError as err:
        raise BipedError(
            f"nothing answers at Ray address {address!r} ({err.strerror or err}); "
            f"start the head there with `ray start --head --port={port}` or fix --address"
        ) from None


class RayEvaluator(Evaluator):
    """Evaluates items as Ray tasks, on a local instance or a cluster.

    Args:
      fn: a picklable top-level callable ``fn(item) -> result``, importable
        by every Ray worker.
      workers: without ``address``, the CPUs of the local instance (None:
        every core).  With ``address`` (or a Ray session that this process
        already had), the most items in flight at once (None: every CPU of
        the cluster, known once entered).
      address: None to start a local instance; else the cluster to connect
        to, e.g. "auto", "127.0.0.1:6379" or "ray://head:10001".
      max_retries: how often a task whose worker died is run again.

    Raises:
      BipedError: if Ray is not installed, ``workers`` is below 1,
        ``max_retries`` is negative, or ``address`` is malformed.
      TypeError: if ``fn`` is not callable or cannot be pickled.
    """

    name = "ray"
    summary = "Ray tasks on a local instance or, with --address, a cluster"
    takes_address = True

    def __init__(
        self,
        fn: Callable[[Any], Any],
        *,
        workers: int | None = None,
        address: str | None = None,
        max_retries: int = DEFAULT_MAX_RETRIES,
    ):
        super().__init__(fn)
        import_ray()  # fail now, with the install hint, not on entry
        check_picklable(fn, kind=self.name)
        self._requested_workers = check_workers(workers, kind=self.name)
        if address is None:  # a local instance starts one worker process per CPU it is given
            check_local_workers(self._requested_workers, kind=self.name)
        if isinstance(max_retries, bool) or not isinstance(max_retries, int) or max_retries < 0:
            raise BipedError(
                f"max_retries must be a whole number >= 0, got {max_retries!r}; "
                f"give e.g. {DEFAULT_MAX_RETRIES}"
            )
        self._host_port = None if address is None else _parse_address(address)
        self._address = None if address is None else address.strip()
        self._max_retries = max_retries
        self._workers: int | None = (
            (self._requested_workers or cpu_count()) if address is None else self._requested_workers
        )
        self._in_flight_cap: int | None = None
        self._owns_ray = False
        self._ray: Any = None
        self._fn_ref: Any = None
        self._remote: Any = None

    @property
    def workers(self) -> int:
        if self._workers is None:
            raise RuntimeError(
                "a Ray cluster's worker count is known once connected; "
                "read workers inside the with block"
            )
        return self._workers

    @property
    def address(self) -> str | None:
        """The cluster address given, or None for a local instance."""
        return self._address

    @property
    def owns_ray(self) -> bool:
        """Whether this evaluator started (or connected) Ray, and will stop it."""
        return self._owns_ray

    def _open(self) -> None:
        ray = import_ray()
        self._ray = ray
        if ray.is_initialized():
            # Someone in this process already chose where Ray runs: use it.
            self._set_cluster_workers()
        elif self._address is None:
            try:
                ray.init(
                    # "local": a new instance even where RAY_ADDRESS is set.
                    address="local",
                    num_cpus=self._workers,
                    include_dashboard=False,
                    log_to_driver=False,
                    logging_level=logging.ERROR,
                )
            except BaseException:
                ray.shutdown()  # whatever half-started
                raise
            self._owns_ray = True
        else:
            self._connect()
            self._set_cluster_workers()
        try:
            self._fn_ref = ray.put(self._fn)
            self._remote = ray.remote(
                num_cpus=1, max_retries=self._max_retries, retry_exceptions=False
            )(_call)
        except BaseException:
            self._close(abort=True)
            raise

    def _connect(self) -> None:
        address = self._address
        ray = self._ray
        if address.startswith("ray://") and importlib.util.find_spec("grpc") is None:
            raise BipedError(
                f"Ray address {address!r} needs Ray Client; pip install "
                "'ray[client]==2.60.0', or run on a cluster machine with --address HEAD:6379"
            )
        if self._host_port is not None:
            _check_reachable(address, *self._host_port)
        try:
            ray.init(address=address, log_to_driver=False, logging_level=logging.ERROR)
        except (ConnectionError, ray.exceptions.RayError, RuntimeError) as err:
            ray.shutdown()
            reason = (str(err).strip().splitlines() or [type(err).__name__])[0]
            token_hint = (
                "" if os.environ.get("RAY_AUTH_MODE", "").lower() == "token"
                else "; a head with a token needs RAY_AUTH_MODE=token and its token (RAY_AUTH_TOKEN or "
                "~/.ray/auth_token) here, see biped/evaluate/ray.py"
            )
            raise BipedError(
                f"could not connect to the Ray cluster at {address!r}: {reason}; check "
                f"`ray status` on the head{token_hint}"
            ) from err
        self._owns_ray = True

    def _set_cluster_workers(self) -> None:
        cluster_cpus = max(1, int(self._ray.cluster_resources().get("CPU", 1)))
        if self._requested_workers is None:
            self._workers = cluster_cpus
        else:
            self._workers = self._requested_workers
            self._in_flight_cap = self._requested_workers

    def _close(self, *, abort: bool) -> None:
        del abort  # map() already cancelled its tasks on the way out
        self._fn_ref = None
        self._remote = None
        if self._owns_ray:
            self._owns_ray = False
            self._ray.shutdown()

    def map(self, items: Sequence[Any]) -> list[Any]:
        self._check_open()
        items = list(items)
        ray = self._ray
        refs: list[Any] = []
        # Chunks as in the process pool (several per worker, so the load
        # balances), to spread Ray's per-task cost of a few ms over several items.
        self._bounds = chunk_bounds(len(items), auto_chunksize(len(items), self.workers))
        try:
            self._submit(items, refs)
            return [result for chunk in ray.get(refs) for result in chunk]
        except ray.exceptions.RayError:
            self._raise_first_error(refs)
            raise  # not reached: some ref holds the error
        except BaseException:  # Ctrl-C: stop the cluster's work now
            self._cancel(refs, force=True)
            raise

    def _submit(self, items: list[Any], refs: list[Any]) -> None:
        """Submits one task per chunk, appending their references to ``refs``."""
        cap = self._in_flight_cap
        in_flight: list[Any] = []
        for start, stop in self._bounds:
            if cap is not None and len(in_flight) >= cap:
                _, in_flight = self._ray.wait(in_flight, num_returns=1)
            ref = self._remote.remote(self._fn_ref, items[start:stop])
            refs.append(ref)
            in_flight.append(ref)

    def _cancel(self, refs: list[Any], *, force: bool) -> None:
        for ref in refs:
            try:
                self._ray.cancel(ref, force=force)
            except Exception:  # already finished, or Ray is going away
                pass

    def _raise_first_error(self, refs: list[Any]) -> None:
        """Raises the error of the first failed item, in input order."""
        ray = self._ray
        for index, ref in enumerate(refs):
            try:
                ray.get(ref)
            except ray.exceptions.RayTaskError as err:
                self._cancel(refs[index + 1 :], force=False)
                cause = err.cause
                if isinstance(cause, BaseException) and not isinstance(
                    cause, ray.exceptions.RayError
                ):
                    raise cause from err  # fn's own exception, original type
                raise self._system_error(index, err) from err
            except ray.exceptions.RayError as err:
                self._cancel(refs[index + 1 :], force=False)
                raise self._system_error(index, err) from err

    def _system_error(self, chunk: int, err: BaseException) -> RuntimeError:
        """A RuntimeError for a failure of Ray, not of fn, on chunk ``chunk``."""
        reason = (str(err).strip().splitlines() or [""])[0]
        if "No module named" in str(err):
            hint = (
                "fn's module must be importable on every Ray worker: install it "
                "there, or put its folder on PYTHONPATH before Ray starts"
            )
        else:
            hint = (
                f"a worker died {self._max_retries + 1} times on them (a crash inside fn, "
                "or out of memory): run those items with the serial evaluator to see it"
            )
        start, stop = self._bounds[chunk]
        count = self._bounds[-1][1]
        return RuntimeError(
            f"Ray could not evaluate items {start}..{stop - 1} of {count} ({type(err).__name__}: "
            f"{reason}); {hint}"
        )
