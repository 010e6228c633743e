"""Headless Chromium for browser tests: find it (or skip), and take screenshots of a page.

Any test module can use it::

    from _browser import chromium, screenshot

    def test_page(tmp_path):
        exe = chromium()                     # the browser's path, or the test is skipped with the reason
        image = screenshot(url, tmp_path / "page.png", (1200, 800), executable=exe)

``.ci/run`` installs Debian's ``chromium`` when it is missing; elsewhere,
``BIPED_CHROMIUM`` may name the executable.  WebGL runs on Chromium's
software renderer (SwiftShader), so no GPU or display is needed.  Chromium is
driven over the DevTools protocol (with the ``websockets`` package that
MuJoCo Studio already depends on): the page loads at a fixed window size, the
screenshot is taken once ``ready`` (a JavaScript expression) holds and
``settle`` seconds have passed, and the browser and its helper processes are
stopped afterwards.
"""

from __future__ import annotations

import base64
import json
import os
import shutil
import signal
import subprocess
import tempfile
import time
import urllib.request
from pathlib import Path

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
)
START_TIMEOUT = 30.0  # s for Chromium to open its DevTools port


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

        self._ws = connect(ws_url, max_size=2**27, open_timeout=START_TIMEOUT)
        self._next = 0

    def call(self, method: str, **params):
        self._next += 1
        self._ws.send(json.dumps({"id": self._next, "method": method, "params": params}))
        while True:
            reply = json.loads(self._ws.recv(timeout=START_TIMEOUT))
            if reply.get("id") == self._next:
                if "error" in reply:
                    raise RuntimeError(f"{method}: {reply['error']}")
                return reply["result"]

    def evaluate(self, expression: str):
        result = self.call("Runtime.evaluate", expression=expression, returnByValue=True)
        return result.get("result", {}).get("value")

    def close(self) -> None:
        self._ws.close()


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
    exe = executable or chromium()
    path = Path(path)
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
                deadline = time.monotonic() + timeout
                while not page.evaluate(f"Boolean({ready})"):
                    if time.monotonic() > deadline:
                        raise TimeoutError(f"{url} was not ready ({ready}) within {timeout:g} s")
                    time.sleep(0.1)
                time.sleep(settle)
                shot = page.call("Page.captureScreenshot", format="png")
            finally:
                page.close()
        finally:
            _stop(proc)
    path.write_bytes(base64.b64decode(shot["data"]))
    return path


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
