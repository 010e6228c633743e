"""``biped view``: MuJoCo Studio's web viewer, serving the biped on a local port.

:func:`view` starts Studio's ``WebViewer`` (shipped with ``mujoco==4.0.1``:
headless Dear ImGui and the physics state streamed over one HTTP/WebSocket
port to a WebAssembly page that renders with WebGL), hands it the biped's
model, and runs Studio's simulation loop with biped's stepper
(:class:`~biped.viewer.live.LiveStepper` or
:class:`~biped.viewer.replay.ReplayPlayer`), Studio's history recorder and
Studio's default application UI, until Ctrl-C, SIGTERM or File > Quit.

Studio 4.0.1's ``WebViewer`` always listens on every interface (``::``; see
the TODO in ``mujoco/studio/web_viewer.py``), and its page has no
authentication.  :class:`_WebViewer` binds the interface asked for instead,
127.0.0.1 unless the caller says otherwise, and :func:`view` prints Studio's
warning when that is not a loopback address.

Studio also prints to stdout: a banner with its own ``localhost`` address, a
"Model changed" line whenever a model is set (the first one before any page
has connected), and its web server's INFO log.  :func:`view` keeps stdout
for the one address it prints itself: Studio's output goes to stderr with
``verbose``, nowhere otherwise (its server's warnings and errors always go
to stderr).
"""

from __future__ import annotations

import contextlib
import errno
import io
import ipaddress
import logging
import math
import os
import signal
import socket
import sys
import threading
import time
from pathlib import Path
from typing import Any, Callable, Iterator, TextIO

import mujoco
from mujoco.studio import app as studio_app
from mujoco.studio import endpoints, launch_thread, messages, sim_history, viewer_handle, viewer_protocol, web_viewer
from mujoco.studio import plugin as studio_plugin
from mujoco.studio import sim as studio_sim

from biped.control.gains import Gains, load_gains
from biped.errors import BipedError
from biped.sim.config import SimConfig
from biped.viewer.episode import episode_model
from biped.viewer.episode import LiveEpisode
from biped.viewer.live import LiveStepper
from biped.viewer.panel import BipedPanel
from biped.viewer.replay import Replay, ReplayPlayer

DEFAULT_HOST = "127.0.0.1"  # loopback only: the page has no authentication
HISTORY_SECONDS = 30.0  # s of simulated time Studio's timeline keeps for scrubbing
STARTUP_TIMEOUT = 30.0  # s to wait for Studio's viewer thread to serve
MAX_AT = 600.0  # s of simulated time a live walk may be started at (--at): about 3 minutes of computing at 1 ms a tick
STUDIO_LOGGER = "WebServer"  # the logger of Studio's web server (mujoco/studio/web/web_server.py), on stdout by default
TITLE = "biped"
UNSAFE_HOST_WARNING = (
    "listening on {host}, not only on this machine: the viewer page has no authentication or "
    "encryption, so anyone who can reach {where} can watch and control the simulation and see "
    "your logs and file paths"
)


class _WebViewer(web_viewer.WebViewer):
    """Studio's WebViewer, listening on ``host`` instead of on every interface."""

    def __init__(self, config: viewer_protocol.ViewerConfig, endpoint: endpoints.ViewerEndpoint, *, host: str,
                 plugins: list[studio_plugin.ViewerPlugin]) -> None:  # fmt: skip
        self._bind_host = host
        super().__init__(config, endpoint, plugins=plugins)

    # WebViewer.__init__ assigns "::" to _host, then binds and announces it; this
    # property keeps the host asked for.
    @property
    def _host(self) -> str:
        return self._bind_host

    @_host.setter
    def _host(self, _: str) -> None:
        pass

    # Studio's handler prints "Model changed: the browser page reloads" for every
    # model, the first one included, when no page can have loaded yet.
    @messages.handler(priority=messages.Priority.INTERNAL)
    def _on_post_model(self, event: messages.PostModelEvent) -> None:
        del event
        self._update_model()
        if self.browsers() > 0:
            print("Model changed: the browser page reloads automatically.", flush=True)

    def browsers(self) -> int:
        """How many browser pages are connected (to Studio's state stream)."""
        return 0 if self._web_server is None else self._web_server.viewer_count


class _ThreadOutput(io.TextIOBase):
    """``sys.stdout`` while the viewer runs: the main thread's writes go to ``main``, other threads' to ``others``.

    Studio prints from its viewer thread; biped prints from the main thread.

    Args:
      main: where the main thread's text goes (the real stdout).
      others: where every other thread's text goes, or None to drop it.
    """

    def __init__(self, main: TextIO, others: TextIO | None):
        super().__init__()
        self._main, self._others = main, others

    def _target(self) -> TextIO | None:
        return self._main if threading.current_thread() is threading.main_thread() else self._others

    def write(self, text: str) -> int:
        target = self._target()
        return len(text) if target is None else target.write(text)

    def flush(self) -> None:
        target = self._target()
        if target is not None:
            target.flush()

    def writable(self) -> bool:
        return True


@contextlib.contextmanager
def _studio_output(verbose: bool) -> Iterator[None]:
    """Studio's output on stderr with ``verbose``, nowhere otherwise; stdout stays biped's.

    Studio prints from its viewer thread (a banner, "Model changed"), logs
    with Python's ``logging`` to stdout (its web server) and from C++ straight
    to file descriptor 1 ("UI session 1 started").  Inside, descriptor 1 goes
    to stderr (``verbose``) or nowhere, and ``sys.stdout`` writes the main
    thread's text to the real stdout through a copy of the old descriptor.
    Studio's warnings and errors reach stderr either way.
    """
    stdout = sys.stdout
    logger = logging.getLogger(STUDIO_LOGGER)
    previous = logger.level, [(h, h.stream) for h in logger.handlers if isinstance(h, logging.StreamHandler)]
    saved_fd, real = _detach_stdout_fd(verbose)
    sys.stdout = _ThreadOutput(real or stdout, sys.stderr if verbose else None)
    logger.setLevel(logging.INFO if verbose else logging.WARNING)
    for handler, _ in previous[1]:
        handler.setStream(sys.stderr)
    try:
        yield
    finally:
        sys.stdout = stdout
        logger.setLevel(previous[0])
        for handler, stream in previous[1]:
            handler.setStream(stream)
        if real is not None:
            real.flush()
            os.dup2(saved_fd, 1)
            real.close()  # and saved_fd with it


def _detach_stdout_fd(verbose: bool) -> tuple[int, TextIO | None]:
    """Points file descriptor 1 at stderr (``verbose``) or /dev/null; returns (a copy of the old one, a stream on it).

    (-1, None) where stdout is not descriptor 1 (a test capturing it, an embedding), which is then left alone.
    """
    try:
        if sys.stdout.fileno() != 1:
            return -1, None
    except (AttributeError, OSError, ValueError):  # io.UnsupportedOperation is an OSError
        return -1, None
    sys.stdout.flush()
    saved = os.dup(1)
    target = os.dup(2) if verbose else os.open(os.devnull, os.O_WRONLY)
    os.dup2(target, 1)
    os.close(target)
    encoding = getattr(sys.stdout, "encoding", None) or "utf-8"
    return saved, open(saved, "w", encoding=encoding, errors="backslashreplace", buffering=1, closefd=True)


def is_loopback(host: str) -> bool:
    """Whether ``host`` names this machine only: every address it stands for is a loopback one.

    Numeric forms the C library accepts count as their address (``127.1`` is
    127.0.0.1); a name counts as the addresses it resolves to (``localhost``).
    """
    try:
        infos = socket.getaddrinfo(host, None, type=socket.SOCK_STREAM)
    except (OSError, UnicodeError):
        return False
    addresses = {info[4][0].split("%")[0] for info in infos}
    try:
        return bool(addresses) and all(ipaddress.ip_address(a).is_loopback for a in addresses)
    except ValueError:
        return False


def check_listen(host: str, port: int) -> None:
    """Raises BipedError unless ``port`` on ``host`` can be listened on (0: Studio picks a free one).

    Args:
      host: an interface address or host name.
      port: TCP port, 0..65535.
    """
    if isinstance(port, bool) or not isinstance(port, int) or not 0 <= port <= 65535:
        raise BipedError(f"port must be an integer from 0 to 65535, got {port!r}")
    if not isinstance(host, str):  # None was "argument of type 'NoneType' is not iterable"
        raise BipedError(f"host must be an interface address or a host name (a text such as '127.0.0.1'), got "
                         f"{type(host).__name__} {host!r:.40}")
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    try:
        socket.getaddrinfo(host, port, family, socket.SOCK_STREAM)
    except (OSError, UnicodeError) as exc:
        raise BipedError(f"cannot listen on host {host!r} ({exc}); give an address such as {DEFAULT_HOST}") from None
    with socket.socket(family, socket.SOCK_STREAM) as sock:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)  # as Studio binds it
        try:
            sock.bind((host, port))  # port 0 too: it checks that the address is one of this machine's
        except OSError as exc:
            if exc.errno == errno.EADDRNOTAVAIL:
                raise BipedError(
                    f"host {host} is not an address of this machine, so nothing can listen on it; give one of its own, "
                    f"{DEFAULT_HOST} (this machine only) or 0.0.0.0 (every interface)"
                ) from None
            reason = "is in use" if exc.errno == errno.EADDRINUSE else f"cannot be used ({exc.strerror})"
            raise BipedError(
                f"port {port} on {host} {reason}; pick another with --port N, or --port 0 for the first free one from 8080"
            ) from None


def url(host: str, port: int) -> str:
    """The address to open in a browser."""
    shown = "127.0.0.1" if host in ("0.0.0.0", "::") else host
    return f"http://[{shown}]:{port}/" if ":" in shown else f"http://{shown}:{port}/"


def check_sim(sim: Any) -> SimConfig:
    """The viewer's ``sim``, or ``SimConfig()`` for None; a BipedError for anything else ('x' was an AttributeError
    once the walk was built, ``{}`` was taken as not given)."""
    if sim is None:
        return SimConfig()
    if not isinstance(sim, SimConfig):
        raise BipedError(f"the viewer's sim must be a SimConfig (SimConfig.for_gains(gains)) or None, "
                         f"got {type(sim).__name__} {sim!r:.40}")
    return sim


def view(
    gains: Gains | str = "walker",
    *,
    sim: SimConfig | None = None,
    replay: str | Path | None = None,
    port: int = 0,
    host: str = DEFAULT_HOST,
    at: float | None = None,
    verbose: bool = False,
    stop: threading.Event | None = None,
    on_ready: Callable[[str], None] | None = None,
    connected: threading.Event | None = None,
) -> signal.Signals | None:
    """Shows the biped in MuJoCo Studio's web viewer until stopped.

    Live (default): the controller with ``gains`` walks the robot of ``sim``
    at the real control period, exactly as ``biped walk`` does (its push and
    slope included, its duration not: the walk goes on until it falls).  With
    ``replay``: a saved ``trajectory.npz`` plays back on the robot of ``sim``.

    Args:
      gains: the gains to walk with (a name, a JSON file or a Gains); ignored with ``replay``.
      sim: the robot, controller, initial condition and episode (default ``SimConfig()``).
      replay: a trajectory written by ``biped walk --out DIR``.
      port: TCP port; 0 takes the first free one from 8080, as Studio does.
      host: the interface to listen on (default loopback only); another one
        prints a warning to stderr, as the page has no authentication.
      at: s of simulated time: start paused there (a live walk is simulated
        up to it first, at most ``MAX_AT``; a replay shows its frame there).
        None: start at 0 s and run.
      verbose: Studio's own output (its banner, its web server's log) on
        stderr; without it only warnings and errors are.
      stop: set it to stop the viewer (Ctrl-C and SIGTERM also do, from the main thread).
      on_ready: called with the page's URL once it is served (default: print it).
      connected: set once a browser page has connected to the viewer.

    Returns:
      The signal that stopped it (SIGINT or SIGTERM, main thread only), or
      None when ``stop`` was set or the page's File > Quit ended it.

    Raises:
      BipedError: for unknown gains, a missing or corrupt trajectory file, a
        port in use, a host that is not this machine's, or an ``at`` outside the walk.
    """
    sim = check_sim(sim)
    check_listen(host, port)
    if at is not None and not (isinstance(at, (int, float)) and not isinstance(at, bool) and math.isfinite(at) and at >= 0):
        raise BipedError(f"--at must be a time in seconds, 0 or more, got {at!r}")
    if replay is None:
        episode = LiveEpisode.from_config(load_gains(gains), sim)
        source = str(gains) if isinstance(gains, (str, Path)) else "given in Python"
        live = LiveStepper(episode, source=source)
        if at is not None:
            if at > MAX_AT:
                raise BipedError(f"--at {at:g} s is longer than a live walk may be started at ({MAX_AT:g} s); give a shorter time")
            live.advance_to(at)
        stepper: studio_plugin.SimPlugin = live
        model, data = episode.model, episode.data
    else:
        recorded = Replay.load(replay)
        model = episode_model(sim.robot, math.radians(recorded.slope_deg), recorded.terrain)
        data = mujoco.MjData(model)
        player = ReplayPlayer(recorded, model, data)
        if at is not None:
            end = float(recorded.time[-1])
            if at > end:
                raise BipedError(f"--at {at:g} s is past the end of the replayed walk ({end:g} s); give a time up to {end:g}")
            player.show(recorded.frame_at(at))
        stepper = player
    if not is_loopback(host):
        where = f"port {port}" if port else "its port"
        print(f"biped view: warning: {UNSAFE_HOST_WARNING.format(host=host, where=where)}", file=sys.stderr, flush=True)

    served = threading.Event()
    viewers: list[_WebViewer] = []

    def on_served(viewer: _WebViewer) -> None:
        viewers.append(viewer)
        served.set()

    plugins = [studio_app.App(studio_app.Config(show_inspector=False)), stepper, BipedPanel(on_ready=on_served)]
    if replay is None:  # a replay is its own history (ReplayPlayer)
        plugins.append(sim_history.SimHistory(min_seconds=HISTORY_SECONDS))
    stop = stop or threading.Event()
    with _stop_on_signals(stop) as caught, _studio_output(verbose), _launch(host, port, plugins) as handle:
        handle.set_model(model, data=data)
        if at is not None:  # after set_model: a new model resets Studio's step control to running
            handle.dispatch(messages.RequestPauseEvent(pause_state=studio_sim.PauseState.NORMAL_PAUSED))
        deadline = time.monotonic() + STARTUP_TIMEOUT
        while not served.wait(0.05):
            if not handle.is_running() or stop.is_set():
                return caught.get("signal")
            if time.monotonic() > deadline:
                raise BipedError(f"MuJoCo Studio's web viewer did not start within {STARTUP_TIMEOUT:g} s")
        (on_ready or _print_url)(url(host, viewers[0].port))
        while handle.is_running() and not stop.is_set():
            handle.sync()
            if connected is not None and not connected.is_set() and viewers[0].browsers() > 0:
                connected.set()
    return caught.get("signal")


def _print_url(address: str) -> None:
    print(f"biped view: serving {address} (Ctrl-C to stop)", flush=True)


@contextlib.contextmanager
def _launch(host: str, port: int, plugins: list) -> Iterator[viewer_handle.ViewerHandle]:
    """Studio's ``launch_web.launch`` with :class:`_WebViewer`: the viewer thread and the sim handle."""
    config = viewer_protocol.ViewerConfig(title=TITLE, gfx="web", http_port=port)
    viewer_plugins, sim_plugins = studio_plugin.split_plugins(plugins)

    def target(endpoint: endpoints.ViewerEndpoint) -> None:
        viewer_protocol.run_viewer_loop(_WebViewer(config, endpoint, host=host, plugins=viewer_plugins))

    try:
        with launch_thread.launch_thread(target, sim_plugins=sim_plugins) as handle:
            yield handle
    except RuntimeError as exc:  # raised on the viewer thread, e.g. the port taken since check_listen
        if "in use" in str(exc):
            raise BipedError(f"port {port} on {host} is in use; pick another with --port N") from None
        raise


@contextlib.contextmanager
def _stop_on_signals(stop: threading.Event) -> Iterator[dict[str, signal.Signals]]:
    """Ctrl-C (SIGINT) and SIGTERM set ``stop`` while inside (main thread only); yields {"signal": the first caught}."""
    caught: dict[str, signal.Signals] = {}
    if threading.current_thread() is not threading.main_thread():
        yield caught
        return

    def on_signal(signum: int, _frame) -> None:
        caught.setdefault("signal", signal.Signals(signum))
        stop.set()

    previous = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)}
    for sig in previous:
        signal.signal(sig, on_signal)
    try:
        yield caught
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
