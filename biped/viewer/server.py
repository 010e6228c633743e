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
"""

from __future__ import annotations

import contextlib
import errno
import ipaddress
import math
import signal
import socket
import sys
import threading
import time
from pathlib import Path
from typing import Callable, Iterator

import mujoco
from mujoco.studio import app as studio_app
from mujoco.studio import endpoints, launch_thread, sim_history, viewer_handle, viewer_protocol, web_viewer
from mujoco.studio import plugin as studio_plugin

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


def is_loopback(host: str) -> bool:
    """Whether ``host`` names this machine only (127.0.0.0/8, ::1 or localhost)."""
    if host.lower() == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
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
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    try:
        socket.getaddrinfo(host, port, family, socket.SOCK_STREAM)
    except (OSError, UnicodeError) as exc:
        raise BipedError(f"cannot listen on host {host!r} ({exc}); give an address such as {DEFAULT_HOST}") from None
    if port == 0:
        return
    with socket.socket(family, socket.SOCK_STREAM) as sock:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)  # as Studio binds it
        try:
            sock.bind((host, port))
        except OSError as exc:
            reason = "is in use" if exc.errno == errno.EADDRINUSE else f"cannot be used ({exc.strerror})"
            raise BipedError(
                f"port {port} on {host} {reason}; pick another with --port N, or --port 0 for the first free one from 8080"
            ) from None


def url(host: str, port: int) -> str:
    """The address to open in a browser."""
    shown = "127.0.0.1" if host in ("0.0.0.0", "::") else host
    return f"http://[{shown}]:{port}/" if ":" in shown else f"http://{shown}:{port}/"


def view(
    gains: Gains | str = "walker",
    *,
    sim: SimConfig | None = None,
    replay: str | Path | None = None,
    port: int = 0,
    host: str = DEFAULT_HOST,
    stop: threading.Event | None = None,
    on_ready: Callable[[str], None] | None = None,
) -> None:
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
      stop: set it to stop the viewer (Ctrl-C and SIGTERM also do, from the main thread).
      on_ready: called with the page's URL once it is served (default: print it).

    Raises:
      BipedError: for unknown gains, a missing or corrupt trajectory file, a
        port in use or a host that cannot be listened on.
    """
    sim = sim or SimConfig()
    check_listen(host, port)
    if replay is None:
        episode = LiveEpisode.from_config(load_gains(gains), sim)
        source = str(gains) if isinstance(gains, (str, Path)) else "given in Python"
        stepper: studio_plugin.SimPlugin = LiveStepper(episode, source=source)
        model, data = episode.model, episode.data
    else:
        recorded = Replay.load(replay)
        model = episode_model(sim.robot, math.radians(recorded.slope_deg))
        data = mujoco.MjData(model)
        stepper = ReplayPlayer(recorded, model, data)
    if not is_loopback(host):
        where = f"port {port}" if port else "its port"
        print(f"biped view: warning: {UNSAFE_HOST_WARNING.format(host=host, where=where)}", file=sys.stderr, flush=True)

    served = threading.Event()
    bound: dict[str, int] = {}

    def on_served(viewer: web_viewer.WebViewer) -> None:
        bound["port"] = viewer.port
        served.set()

    plugins = [studio_app.App(studio_app.Config(show_inspector=False)), stepper, BipedPanel(on_ready=on_served)]
    if replay is None:  # a replay is its own history (ReplayPlayer)
        plugins.append(sim_history.SimHistory(min_seconds=HISTORY_SECONDS))
    stop = stop or threading.Event()
    with _stop_on_signals(stop), _launch(host, port, plugins) as handle:
        handle.set_model(model, data=data)
        deadline = time.monotonic() + STARTUP_TIMEOUT
        while not served.wait(0.05):
            if not handle.is_running() or stop.is_set():
                return
            if time.monotonic() > deadline:
                raise BipedError(f"MuJoCo Studio's web viewer did not start within {STARTUP_TIMEOUT:g} s")
        (on_ready or _print_url)(url(host, bound["port"]))
        while handle.is_running() and not stop.is_set():
            handle.sync()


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
def _stop_on_signals(stop: threading.Event) -> Iterator[None]:
    """Ctrl-C (SIGINT) and SIGTERM set ``stop`` while inside (main thread only)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)}
    for sig in previous:
        signal.signal(sig, lambda *_: stop.set())
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
