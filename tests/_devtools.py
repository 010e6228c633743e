"""Headless Chromium driven over the DevTools protocol: pages that keep drawing, and input.

:func:`tests._browser.screenshot` takes one screenshot when the page has
loaded, which suits a static page.  MuJoCo Studio's web viewer keeps drawing
with WebGL long after it loaded, so its tests need a live page instead:
:func:`open_page` opens a URL in headless Chromium (found or installed by
:func:`tests._browser.chromium`) with WebGL on Chromium's software renderer
(SwiftShader), and yields the page's DevTools connection, with the
``websockets`` package MuJoCo Studio already depends on::

    from _devtools import open_page

    with open_page(url, (800, 600)) as page:      # skips the test, with the reason, without Chromium
        page.wait("document.readyState === 'complete'")
        page.call("Input.dispatchKeyEvent", type="keyDown", key=" ", code="Space", windowsVirtualKeyCode=32, text=" ")
        page.screenshot(tmp_path / "after.png")

The browser and every helper process it started are stopped after the block.
"""

from __future__ import annotations

import base64
import contextlib
import json
import os
import signal
import subprocess
import tempfile
import time
import urllib.request
from pathlib import Path
from typing import Iterator

from _browser import chromium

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
