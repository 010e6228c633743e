"""Headless Chromium for browser tests: find it (or skip), and take screenshots of a page.

Any test module can use it::

    from _browser import chromium, open_page, screenshot

    def test_page(tmp_path):
        exe = chromium()                     # the browser's path, or the test is skipped with the reason
        png = screenshot(url, tmp_path / "page.png", (1200, 800), executable=exe)
        with open_page(url, (800, 600), executable=exe) as page:   # to interact, or to shoot repeatedly
            page.wait("document.readyState === 'complete'")
            page.call("Input.dispatchKeyEvent", type="keyDown", key=" ")
            page.screenshot(tmp_path / "after.png")

``.ci/run`` installs Debian's ``chromium`` when it is missing; elsewhere,
``BIPED_CHROMIUM`` may name the executable.  WebGL runs on Chromium's
software renderer (SwiftShader), so no GPU or display is needed.  Chromium is
driven over the DevTools protocol (with the ``websockets`` package that
MuJoCo Studio already depends on): the page loads at a fixed window size,
:func:`screenshot` waits until ``ready`` (a JavaScript expression) holds and
``settle`` seconds have passed, and the browser and its helper processes are
stopped afterwards.
"""

from __future__ import annotations

import base64
import contextlib
import json
import os
import shutil
import signal
import subprocess
import tempfile
import time
import urllib.request
from pathlib import Path
from typing import Iterator

import pytest

CANDIDATES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")
FLAGS = (
    "--headless=new",
    "--no-sandbox",  # CI runs as root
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
START_TIMEOUT = 30.0  # s for Chromium to open its DevTools port
CALL_TIMEOUT = 180.0  # s for one DevTools command (a screenshot waits for a frame: software WebGL on a busy machine is slow)


def find_chromium() -> str | None:
    """The Chromium executable: ``$BIPED_CHROMIUM``, else the first of CANDIDATES on PATH."""
    named = os.environ.get("BIPED_CHROMIUM")
    if named:
        return named if shutil.which(named) else None
    for name in CANDIDATES:
        path = shutil.which(name)
        if path:
            return path
    return None


def chromium() -> str:
    """The Chromium executable, or skips the calling test saying why there is none."""
    path = find_chromium()
    if path is None:
        pytest.skip(
            "no Chromium on this machine (looked for $BIPED_CHROMIUM, "
            + ", ".join(CANDIDATES)
            + "); .ci/run installs Debian's chromium with apt-get, or run: apt-get install -y chromium"
        )
    return path


class _DevTools:
    """One page's DevTools connection: call(method, **params) -> result."""

    def __init__(self, ws_url: str):
        from websockets.sync.client import connect

        self._connection = connect(ws_url, max_size=2**27, open_timeout=START_TIMEOUT)
        self._ws = self._connection.__enter__()  # websockets wants its connections used as context managers
        self._next = 0

    def call(self, method: str, **params):
        self._next += 1
        self._ws.send(json.dumps({"id": self._next, "method": method, "params": params}))
        while True:
            reply = json.loads(self._ws.recv(timeout=CALL_TIMEOUT))
            if reply.get("id") == self._next:
                if "error" in reply:
                    raise RuntimeError(f"{method}: {reply['error']}")
                return reply["result"]

    def evaluate(self, expression: str):
        result = self.call("Runtime.evaluate", expression=expression, returnByValue=True)
        return result.get("result", {}).get("value")

    def wait(self, ready: str, timeout: float = 60.0) -> None:
        """Waits until the JavaScript expression ``ready`` is true; TimeoutError after ``timeout`` s."""
        deadline = time.monotonic() + timeout
        while not self.evaluate(f"Boolean({ready})"):
            if time.monotonic() > deadline:
                raise TimeoutError(f"the page was not ready ({ready}) within {timeout:g} s")
            time.sleep(0.1)

    def screenshot(self, path: str | Path) -> Path:
        """Saves a PNG of the page as it is now."""
        shot = self.call("Page.captureScreenshot", format="png")
        path = Path(path)
        path.write_bytes(base64.b64decode(shot["data"]))
        return path

    def close(self) -> None:
        self._connection.__exit__(None, None, None)


@contextlib.contextmanager
def open_page(url: str, size: tuple[int, int] = (1200, 800), *, executable: str | None = None) -> Iterator[_DevTools]:
    """Headless Chromium showing ``url`` at ``size`` (CSS px, scale 1) for the block.

    Yields the page's DevTools connection: ``page.call(method, **params)``
    sends any DevTools command (``Input.dispatchKeyEvent`` ...),
    ``page.evaluate(js)`` returns a JavaScript value, ``page.screenshot(path)``
    saves a PNG.  The browser and all its helper processes are stopped after.
    """
    exe = executable or chromium()
    width, height = size
    with tempfile.TemporaryDirectory(prefix="biped-chromium-") as profile:
        proc = subprocess.Popen(
            [exe, *FLAGS, "--remote-debugging-port=0", f"--user-data-dir={profile}", f"--window-size={width},{height}", "about:blank"],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            start_new_session=True,  # its own process group: stopped with all its helpers below
        )
        try:
            page = _DevTools(_page_socket(Path(profile) / "DevToolsActivePort", proc))
            try:
                page.call("Emulation.setDeviceMetricsOverride", width=width, height=height, deviceScaleFactor=1, mobile=False)
                page.call("Page.enable")
                page.call("Page.navigate", url=url)
                yield page
            finally:
                page.close()
        finally:
            _stop(proc)


def screenshot(
    url: str,
    path: str | Path,
    size: tuple[int, int] = (1200, 800),
    *,
    ready: str = "document.readyState === 'complete'",
    settle: float = 3.0,
    timeout: float = 60.0,
    executable: str | None = None,
) -> Path:
    """Loads ``url`` in headless Chromium and saves a PNG of the window.

    Args:
      url: the page.
      path: where the PNG goes.
      size: (width, height) of the window in CSS pixels (device scale 1).
      ready: a JavaScript expression; the screenshot waits until it is true.
      settle: s to wait after ``ready`` (for a page that keeps drawing).
      timeout: s to wait for ``ready`` at most.
      executable: the browser (default :func:`chromium`).

    Returns:
      ``path``.

    Raises:
      TimeoutError: if ``ready`` never became true.
    """
    with open_page(url, size, executable=executable) as page:
        page.wait(ready, timeout)
        time.sleep(settle)
        return page.screenshot(path)


def _page_socket(port_file: Path, proc: subprocess.Popen) -> str:
    """The DevTools WebSocket URL of the browser's first page."""
    deadline = time.monotonic() + START_TIMEOUT
    while True:
        if proc.poll() is not None:
            raise RuntimeError(f"Chromium exited with code {proc.returncode} before opening DevTools")
        text = port_file.read_text() if port_file.exists() else ""
        if text.strip():
            port = int(text.split()[0])
            targets = json.load(urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list", timeout=START_TIMEOUT))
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
