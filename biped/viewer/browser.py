"""Headless Chromium driven over the DevTools protocol: a live page, its input and its screenshots.

MuJoCo Studio's web page keeps drawing with WebGL long after it loaded, so a
plain ``chromium --screenshot`` catches it blank.  :func:`open_page` opens a
URL in headless Chromium with WebGL on Chromium's software renderer
(SwiftShader, no GPU or display needed) and yields the page's DevTools
connection, over the ``websockets`` package MuJoCo Studio depends on::

    with open_page(url, (800, 600), executable=find_chromium()) as page:
        page.wait("document.readyState === 'complete'")
        page.screenshot("page.png")

The browser and every helper process it started are stopped after the block.
``biped view --screenshot`` (:mod:`biped.viewer.screenshot`) and the browser
tests both drive Chromium through this module.
"""

from __future__ import annotations

import base64
import contextlib
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import urllib.request
from pathlib import Path
from typing import Any, Iterator

from biped.errors import BipedError

CHROMIUM_NAMES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")
FLAGS = (
    "--headless=new",
    "--no-sandbox",  # CI and containers run as root
    "--use-angle=swiftshader",  # WebGL on the CPU
    "--enable-unsafe-swiftshader",
    "--no-first-run",
    "--no-default-browser-check",
    "--disable-extensions",
    "--mute-audio",
    "--hide-scrollbars",
    "--disable-breakpad",  # no crash handler processes, which would outlive the process group
    "--disable-crash-reporter",
)
#: Chromium puts its singleton socket at $TMPDIR/.org.chromium.Chromium.XXXXXX/SingletonSocket, and a Unix
#: socket's path holds at most 107 bytes: with a TMPDIR of 63 characters or more Chromium 14x aborts (SIGABRT)
#: before it opens DevTools (measured: 62 opens, 63 aborts; pytest-xdist's tmp_path folders are that long).
MAX_TMPDIR = 62
#: A TMPDIR longer than this is swapped for the first writable of :data:`SHORT_TMPDIRS` in Chromium's environment.
SHORT_ENOUGH = 40
SHORT_TMPDIRS = ("/tmp", "/var/tmp", "/dev/shm")
START_TIMEOUT = 30.0  # s for Chromium to open its DevTools port
CALL_TIMEOUT = 180.0  # s for one DevTools command (a screenshot waits for a frame: software WebGL on a busy machine is slow)


def find_chromium() -> str:
    """The path of a Chromium (or Chrome) binary on PATH.

    Raises:
      BipedError: if there is none, naming how to install one.
    """
    path = next((found for name in CHROMIUM_NAMES if (found := shutil.which(name))), None)
    if path is None:
        raise BipedError(
            f"no Chromium on PATH (looked for {', '.join(CHROMIUM_NAMES)}), which draws the page headless; "
            "install one (Debian/Ubuntu: apt-get install chromium) or open the page in a browser instead"
        )
    return path


class Page:
    """One page's DevTools connection.

    Args:
      ws_url: the page's DevTools WebSocket URL.
    """

    def __init__(self, ws_url: str):
        from websockets.sync.client import connect

        self._connection = connect(ws_url, max_size=2**27, open_timeout=START_TIMEOUT)
        self._ws = self._connection.__enter__()  # websockets wants its connections used as context managers
        self._next = 0

    def call(self, method: str, **params: Any) -> dict[str, Any]:
        """Sends a DevTools command (``Input.dispatchKeyEvent``, ...) and returns its result.

        Raises:
          RuntimeError: if the browser answers with an error.
        """
        self._next += 1
        self._ws.send(json.dumps({"id": self._next, "method": method, "params": params}))
        while True:
            reply = json.loads(self._ws.recv(timeout=CALL_TIMEOUT))
            if reply.get("id") == self._next:
                if "error" in reply:
                    raise RuntimeError(f"{method}: {reply['error']}")
                return reply["result"]

    def evaluate(self, expression: str) -> Any:
        """The value of a JavaScript expression in the page."""
        result = self.call("Runtime.evaluate", expression=expression, returnByValue=True)
        return result.get("result", {}).get("value")

    def wait(self, ready: str, timeout: float = 60.0) -> None:
        """Waits until the JavaScript expression ``ready`` is true.

        Raises:
          TimeoutError: after ``timeout`` s.
        """
        deadline = time.monotonic() + timeout
        while not self.evaluate(f"Boolean({ready})"):
            if time.monotonic() > deadline:
                raise TimeoutError(f"the page was not ready ({ready}) within {timeout:g} s")
            time.sleep(0.1)

    def png(self) -> bytes:
        """A PNG of the page as it is now."""
        return base64.b64decode(self.call("Page.captureScreenshot", format="png")["data"])

    def screenshot(self, path: str | Path) -> Path:
        """Saves a PNG of the page as it is now to ``path``."""
        from biped.outputs import write_bytes  # atomic, never through a link

        return write_bytes(path, self.png())

    def close(self) -> None:
        """Closes the DevTools connection (the browser itself is stopped by :func:`open_page`)."""
        self._connection.__exit__(None, None, None)


@contextlib.contextmanager
def open_page(url: str, size: tuple[int, int] = (1200, 800), *, executable: str | None = None) -> Iterator[Page]:
    """Headless Chromium showing ``url`` at ``size`` = (width, height) CSS px, scale 1, for the block.

    Args:
      url: the page.
      size: px, the window.
      executable: the Chromium binary (default :func:`find_chromium`).

    Yields:
      The page's DevTools connection.

    Raises:
      BipedError: if there is no Chromium, or no temporary folder short enough for it
        (:func:`chromium_environment`).
    """
    exe = executable or find_chromium()
    width, height = size
    env = chromium_environment()
    with tempfile.TemporaryDirectory(prefix="biped-chromium-") as profile:
        proc = subprocess.Popen(
            [exe, *FLAGS, "--remote-debugging-port=0", f"--user-data-dir={profile}", f"--window-size={width},{height}", "about:blank"],
            env=env,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            start_new_session=True,  # its own process group: stopped with all its helpers below
            preexec_fn=_die_with_parent,
        )
        try:
            page = Page(_page_socket(Path(profile) / "DevToolsActivePort", proc))
            try:
                page.call("Emulation.setDeviceMetricsOverride", width=width, height=height, deviceScaleFactor=1, mobile=False)
                page.call("Page.enable")
                page.call("Page.navigate", url=url)
                yield page
            finally:
                page.close()
        finally:
            _stop(proc)


def chromium_environment(environ: dict[str, str] | None = None) -> dict[str, str]:
    """The environment Chromium runs in: ``environ`` (default ``os.environ``) with a TMPDIR short enough for its socket.

    Raises:
      BipedError: if the temporary folder is too long and no short folder is writable.
    """
    env = dict(os.environ if environ is None else environ)
    tmp = env.get("TMPDIR") or tempfile.gettempdir()
    if len(tmp) <= SHORT_ENOUGH:
        return env
    for folder in SHORT_TMPDIRS:
        if os.path.isdir(folder) and os.access(folder, os.W_OK | os.X_OK):
            return {**env, "TMPDIR": folder}
    if len(tmp) <= MAX_TMPDIR:
        return env
    raise BipedError(f"the temporary folder {tmp} is {len(tmp)} characters long and Chromium's socket path allows "
                     f"{MAX_TMPDIR}; set TMPDIR to a shorter writable folder")  # fmt: skip


def _die_with_parent() -> None:
    """In the child before exec: on Linux, the kernel sends it SIGKILL when its parent dies, so a
    ``kill -9`` of biped (which never reaches the ``finally`` that stops the browser) leaves no
    Chromium running; its helpers exit when it does."""
    if sys.platform.startswith("linux"):
        import ctypes

        PR_SET_PDEATHSIG = 1
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGKILL)


def _page_socket(port_file: Path, proc: subprocess.Popen) -> str:
    """The DevTools WebSocket URL of the browser's first page."""
    deadline = time.monotonic() + START_TIMEOUT
    while True:
        if proc.poll() is not None:
            raise RuntimeError(f"Chromium exited with code {proc.returncode} before opening DevTools")
        text = port_file.read_text() if port_file.exists() else ""
        if text.strip():
            port = int(text.split()[0])
            with urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list", timeout=START_TIMEOUT) as response:
                targets = json.load(response)
            pages = [t for t in targets if t.get("type") == "page"]
            if pages:
                return pages[0]["webSocketDebuggerUrl"]
        if time.monotonic() > deadline:
            raise TimeoutError(f"Chromium opened no DevTools port within {START_TIMEOUT:g} s")
        time.sleep(0.05)


def _stop(proc: subprocess.Popen) -> None:
    """Stops Chromium and every helper process it started (its whole process group)."""
    for sig in (signal.SIGTERM, signal.SIGKILL):  # SIGKILL: whatever is left of the group
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            break
        try:
            proc.wait(5.0)
        except subprocess.TimeoutExpired:
            pass
    proc.wait(5.0)
