"""biped view --speed in a real browser: a key pressed on Studio's page changes the commanded speed.

Skipped, with the reason, where no Chromium can be found (as tests/test_browser_viewer.py).
"""

from __future__ import annotations

import time

import pytest

from _browser import chromium
from _devtools import open_page
from _viewer import free_port, running_viewer
from test_browser_viewer import shows_robot as _shows


def shows_robot(page) -> bool:
    """The page's screenshot shows the robot (tests/test_browser_viewer.py's check)."""
    import tempfile
    from pathlib import Path

    with tempfile.TemporaryDirectory() as folder:
        path = page.screenshot(Path(folder) / "page.png")
        return _shows(path)

pytestmark = pytest.mark.browser

TIMEOUT = 240.0  # s: software WebGL on a busy 2-core machine is slow to draw the first frames


def _press_plus(page) -> None:
    """Shift, then = (the + key), as a keyboard sends them, after a click on the scene that gives it the focus."""
    for kind in ("mousePressed", "mouseReleased"):
        page.call("Input.dispatchMouseEvent", type=kind, x=600, y=450, button="left", clickCount=1)
    shift = dict(key="Shift", code="ShiftLeft", windowsVirtualKeyCode=16)
    plus = dict(key="+", code="Equal", windowsVirtualKeyCode=187, modifiers=8)
    page.call("Input.dispatchKeyEvent", type="keyDown", modifiers=8, **shift)
    time.sleep(0.3)
    page.call("Input.dispatchKeyEvent", type="keyDown", text="+", **plus)
    time.sleep(0.3)
    page.call("Input.dispatchKeyEvent", type="keyUp", **plus)
    page.call("Input.dispatchKeyEvent", type="keyUp", modifiers=0, **shift)


def test_plus_raises_the_commanded_speed(tmp_path):
    chromium()
    with running_viewer("--gains", "cruise", "--speed", "0.6", "--port", free_port()) as viewer:
        viewer.wait_page()
        with open_page(viewer.url, (800, 600)) as page:
            page.wait("document.readyState === 'complete'", TIMEOUT)
            t0 = time.monotonic()
            while not shows_robot(page):  # the page takes keys once Studio's first frames are drawn
                assert time.monotonic() - t0 < TIMEOUT, "no robot on the page"
                time.sleep(2.0)
            _press_plus(page)
            while not any("commanded speed" in line for line in viewer.stderr):  # the streamed page lags by seconds
                assert time.monotonic() - t0 < TIMEOUT, "".join(viewer.stderr)
                time.sleep(1.0)
        viewer.stop()
    said = [line for line in viewer.stderr if "commanded speed" in line]
    assert said[0].startswith("biped view: commanded speed 0.65 m/s from ")  # 0.6 + 0.05
