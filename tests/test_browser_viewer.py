"""biped view in a real browser: headless Chromium loads Studio's page and shows the walking robot.

Skipped, with the reason, where no Chromium can be found (``.ci/run``
installs Debian's ``chromium``).  WebGL runs on Chromium's software renderer.

This module's code path also makes the README's screenshot::

    .venv/bin/python tests/test_browser_viewer.py docs/viewer.png
"""

from __future__ import annotations

import math
import signal
import sys
import time
import urllib.request
from pathlib import Path

import numpy as np
import pytest
from mujoco.studio.web import state_payload
from PIL import Image

sys.path.insert(0, str(Path(__file__).parent))  # for the __main__ block below

import biped  # noqa: E402
from _browser import chromium  # noqa: E402
from _cli import run_cli  # noqa: E402
from _devtools import open_page  # noqa: E402
from _viewer import free_port, running_viewer  # noqa: E402
from biped.robot.spec import RobotSpec  # noqa: E402
from biped.viewer.episode import episode_model  # noqa: E402
from biped.viewer.panel import CAMERA_DISTANCE  # noqa: E402

pytestmark = pytest.mark.browser

WINDOW = (1200, 800)  # px, the README screenshot's browser window
TEST_WINDOW = (800, 600)  # px, the tests': smaller draws faster in software (0.4 frames/s at 1200x800, 1.0 at 640x480)
SHOW_TIMEOUT = 240.0  # s for the robot to appear (software WebGL on a busy 2-core machine is slow)
CENTRE = (0.3, 0.7, 0.2, 0.9)  # the part of the window the camera keeps the torso in: x0, x1, y0, y1 fractions


def _median_colour(pixels: np.ndarray) -> np.ndarray:
    return np.median(pixels.reshape(-1, 3), axis=0)


def robot_pixels(png: Path) -> int:
    """How many pixels near the window's centre show the robot.

    The camera tracks the torso, so the robot is in the middle of the window,
    with the background (the sky) above it and the floor below.  A robot pixel
    is one that is neither the background colour (the centre's top row) nor
    the floor colour (its bottom row), and has the blue-grey tint of the
    robot's links (blue above red, which neither the black sky nor the beige
    floor nor their shadows have).
    """
    image = np.asarray(Image.open(png).convert("RGB")).astype(float)
    height, width = image.shape[:2]
    x0, x1, y0, y1 = CENTRE
    centre = image[int(y0 * height) : int(y1 * height), int(x0 * width) : int(x1 * width)]
    background, floor = _median_colour(centre[0]), _median_colour(centre[-1])
    far = lambda colour: np.linalg.norm(centre - colour, axis=-1) > 40  # noqa: E731 - distance in RGB units
    bluish = centre[..., 2] > centre[..., 0] + 20
    return int((far(background) & far(floor) & bluish).sum())


def torso_area_px(window_height: int) -> float:
    """px², the torso's side-on area on screen if the 3D view were the window's height (an upper bound)."""
    spec, model = RobotSpec(), episode_model(RobotSpec(), 0.0)
    fovy = math.radians(model.vis.global_.fovy)
    metres_per_px = 2 * CAMERA_DISTANCE * math.tan(fovy / 2) / window_height
    return spec.torso_width * spec.torso_height / metres_per_px**2


def shows_robot(png: Path) -> bool:
    """At least a quarter of the torso's area is robot-coloured near the centre (a blank canvas has none)."""
    return robot_pixels(png) >= torso_area_px(Image.open(png).height) / 4


def capture_viewer(url: str, path: Path, *, size: tuple[int, int] = WINDOW, settle: float = 0.0) -> float:
    """Opens ``url`` in headless Chromium and saves a screenshot once it shows the robot.

    Returns:
      s from opening the page until a screenshot showed the robot.

    Raises:
      AssertionError: if the robot did not show within SHOW_TIMEOUT.
    """
    t0 = time.monotonic()
    with open_page(url, size) as page:
        page.wait("document.readyState === 'complete'", SHOW_TIMEOUT)
        while True:
            time.sleep(1.0)
            page.screenshot(path)
            if shows_robot(path):
                shown = time.monotonic() - t0
                break
            assert time.monotonic() - t0 < SHOW_TIMEOUT, f"no robot on the page after {SHOW_TIMEOUT:g} s ({robot_pixels(path)} px)"
        if settle:
            time.sleep(settle)
            page.screenshot(path)
    return shown


def _get(url: str) -> tuple[int, str, bytes]:
    with urllib.request.urlopen(url, timeout=30) as response:
        return response.status, response.headers.get("Content-Type", ""), response.read()


def test_view_serves_the_page_and_chromium_shows_the_walking_robot(tmp_path):
    chromium()  # skips here, with the reason, when there is no browser
    port = free_port()
    with running_viewer("--gains", "walker", "--port", port) as viewer:
        served_s = viewer.wait_page()
        status, kind, html = _get(viewer.url)
        assert status == 200 and kind.startswith("text/html") and b"<canvas" in html
        status, _, model = _get(viewer.url + "model")
        assert status == 200 and model == state_payload.serialize_model_bundle(episode_model(RobotSpec(), 0.0))

        shown_s = capture_viewer(viewer.url, tmp_path / "viewer.png", size=TEST_WINDOW)
        assert shows_robot(tmp_path / "viewer.png")

        code, stop_s = viewer.stop(signal.SIGINT)
        assert code == 130 and stop_s < 5.0, (code, stop_s, viewer.stderr)
        assert not viewer.group_alive()
    print(f"page served {served_s:.2f} s after start; robot on screen {shown_s:.1f} s after opening; stopped {stop_s:.2f} s after SIGINT")


def test_blank_canvas_shows_no_robot(tmp_path):
    """The check above can fail: the page before a model arrives, and a blank image, show no robot."""
    blank = tmp_path / "blank.png"
    Image.new("RGB", WINDOW, (0, 0, 0)).save(blank)
    assert robot_pixels(blank) == 0 and not shows_robot(blank)


def test_replay_plays_in_the_browser(tmp_path):
    chromium()
    walk = tmp_path / "trajectory.npz"
    biped.simulate("walker", duration=5.5).save(walk)
    with running_viewer("--replay", walk, "--port", free_port()) as viewer:
        viewer.wait_page()
        capture_viewer(viewer.url, tmp_path / "replay.png", size=TEST_WINDOW)
        assert shows_robot(tmp_path / "replay.png")
        code, stop_s = viewer.stop(signal.SIGINT)
        assert code == 130 and stop_s < 5.0


def test_view_screenshot_writes_the_robot_at_the_time_asked(tmp_path):
    """biped view --screenshot: headless, no browser window of the test's own, the robot on screen, paused at --at."""
    chromium()
    png = tmp_path / "viewer.png"
    proc = run_cli("view", "--screenshot", png, "--at", "1.5", timeout=900)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout == f"wrote {png}\n"  # the one line: no address, no Studio banner or log
    assert Image.open(png).size == (1200, 800) and shows_robot(png)


if __name__ == "__main__":  # the README's screenshot: python tests/test_browser_viewer.py docs/viewer.png
    out = Path(sys.argv[1] if len(sys.argv) > 1 else "docs/viewer.png")
    with running_viewer("--gains", "walker", "--port", free_port()) as viewer:
        served = viewer.wait_page()
        shown = capture_viewer(viewer.url, out, settle=4.0)
    print(f"wrote {out}: page served {served:.2f} s after start, robot shown {shown:.1f} s after opening the page")
