"""``biped view --screenshot FILE``: a PNG of the viewer's page, drawn by headless Chromium.

For the docs and for users without a display: :func:`screenshot` serves the
page as :func:`biped.viewer.view` does, on loopback, paused at the simulated
time asked for (a live walk is simulated up to it first), opens it in
headless Chromium (:mod:`biped.viewer.browser`, WebGL on the CPU), waits until
the page has connected and its picture holds still, writes that picture and
stops the viewer.  Nothing else is left running.
"""

from __future__ import annotations

import signal
import threading
import time
from pathlib import Path

from biped.control.gains import Gains
from biped.errors import BipedError
from biped.outputs import write_bytes
from biped.sim.config import SimConfig
from biped.viewer.browser import find_chromium, open_page
from biped.viewer.server import DEFAULT_HOST, check_sim, view

SIZE = (1200, 800)  # px, the browser window
SHOW_TIMEOUT = 600.0  # s for the page to connect and draw (software WebGL on a busy 2-core machine takes minutes)
POLL = 1.0  # s between two looks at the page, once it has connected
STILL_LOOKS = 3  # looks in a row that must show the same picture (the 3D view may be drawn before Studio's windows)
CHANGED_LEVELS = 24  # of 255: a pixel that moved less is the renderer's frame-to-frame jitter (anti-aliasing), not a change
CHANGED_FRACTION = 0.002  # of the pixels: a picture changed by fewer is the same (a window moving changes far more)
STATUS_BAR = 64  # px at the bottom of the page: Studio's status bars, whose data rate and frame rate always change


class Interrupted(KeyboardInterrupt):
    """Ctrl-C or SIGTERM stopped a screenshot before it was written.

    Attributes:
      signal: the signal (SIGINT or SIGTERM).
    """

    def __init__(self, sig: signal.Signals):
        super().__init__(sig.name)
        self.signal = sig


def screenshot(
    png: str | Path,
    gains: Gains | str = "walker",
    *,
    sim: SimConfig | None = None,
    replay: str | Path | None = None,
    at: float = 0.0,
    size: tuple[int, int] = SIZE,
    timeout: float = SHOW_TIMEOUT,
    verbose: bool = False,
) -> Path:
    """Writes a PNG of the viewer's page with the robot at simulated time ``at``.

    Args:
      png: the file to write (its folder must exist).
      gains: the gains of the live walk (a name, a JSON file or a Gains); ignored with ``replay``.
      sim: the robot, controller, initial condition and episode (default ``SimConfig()``).
      replay: a trajectory written by ``biped walk --out DIR`` to show instead.
      at: s of simulated time shown (the viewer paused there).
      size: px, (width, height) of the browser window, hence of the PNG.
      timeout: s to wait for the page to connect and hold still.
      verbose: Studio's own output on stderr (see :func:`biped.viewer.view`).

    Returns:
      The path written.

    Raises:
      BipedError: if there is no Chromium, the file cannot be written, the
        page showed nothing within ``timeout``, or for :func:`biped.viewer.view`'s reasons.
      Interrupted: if Ctrl-C or SIGTERM stopped it first (nothing is written).
    """
    from biped.inputs import blocking_file, check_examinable

    png = check_examinable(png, "--screenshot")
    if png.is_dir():
        raise BipedError(f"--screenshot {png} is a folder; give a file name such as {png / 'viewer.png'}")

    if png.suffix.lower() != ".png":  # refused before a walk is simulated and a browser started, not after
        raise BipedError(f"--screenshot writes a PNG image; give a file name ending in .png, got {str(png)!r}")
    if (file := blocking_file(png)) is not None:
        raise BipedError(f"--screenshot {png} lies inside the file {file}, not a folder; give a path in a folder")
    if not png.parent.is_dir():
        raise BipedError(f"--screenshot {png}: the folder {png.parent} does not exist; create it first")
    check_sim(sim)  # before a browser is looked for
    try:
        width, height = size
    except (TypeError, ValueError):  # None, 5, (1, 2, 3) were Python's own errors
        raise BipedError(f"the screenshot size must be (width, height) in whole pixels, got {size!r:.40}") from None
    if not (isinstance(width, int) and isinstance(height, int) and 100 <= width <= 8000 and 100 <= height <= 8000):
        raise BipedError(f"the screenshot size must be whole pixels from 100 to 8000, got {size!r}")
    executable = find_chromium()
    stop, connected = threading.Event(), threading.Event()
    outcome: dict[str, object] = {}

    def capture(url: str) -> None:
        try:
            outcome["png"] = _capture(url, size, executable, timeout, stop, connected)
        except BaseException as exc:  # handed to the main thread, which raises it
            outcome["error"] = exc
        finally:
            stop.set()

    def on_ready(url: str) -> None:  # on the main thread, which keeps running the viewer meanwhile
        threading.Thread(target=capture, args=(url,), name="biped-screenshot", daemon=True).start()

    caught = view(gains, sim=sim, replay=replay, port=0, host=DEFAULT_HOST, at=at, verbose=verbose, stop=stop,
                  on_ready=on_ready, connected=connected)  # fmt: skip
    if caught is not None:
        raise Interrupted(caught)
    if "error" in outcome:
        error = outcome["error"]
        if isinstance(error, BipedError):
            raise error
        raise BipedError(f"headless Chromium could not draw the viewer's page ({error}); try again") from None
    if "png" not in outcome:
        raise BipedError("the viewer stopped before the page was drawn (File > Quit?); run it again")
    try:
        return write_bytes(png, outcome["png"])
    except OSError as exc:
        raise BipedError(f"cannot write {png} ({exc.strerror}); give a file in a writable folder") from None


def _capture(url: str, size: tuple[int, int], executable: str, timeout: float, stop: threading.Event,
             connected: threading.Event) -> bytes:  # fmt: skip
    """The page's PNG once it has connected and ``STILL_LOOKS`` looks ``POLL`` s apart show the same picture.

    The whole page is one WebGL canvas (the 3D view and Studio's Dear ImGui
    windows), so "drawn" is read from the picture: the same ``STILL_LOOKS``
    times in a row (up to the renderer's frame-to-frame jitter, and the status
    bars at the bottom aside), and not a blank canvas.
    """
    previous, same = None, 0
    deadline = time.monotonic() + timeout
    with open_page(url, size, executable=executable) as page:
        while not stop.is_set():
            if time.monotonic() > deadline:
                raise BipedError(
                    f"headless Chromium did not show the viewer's page within {timeout:g} s "
                    f"({'it kept changing' if connected.is_set() else 'it never connected'}); try again on a less busy machine"
                )
            time.sleep(POLL)
            if not connected.is_set():
                continue
            try:
                shot = page.png()
            except TimeoutError:  # no frame within CALL_TIMEOUT (a busy machine): look again until the deadline
                continue
            picture = still_part(shot)
            same = same + 1 if picture is not None and previous is not None and looks_same(picture, previous) else 0
            if same >= STILL_LOOKS - 1:
                return shot
            previous = picture
    raise BipedError("the viewer stopped before the page was drawn")


def still_part(png: bytes) -> "np.ndarray | None":
    """The picture above Studio's status bars as an (h, w, 3) array, or None for a blank canvas."""
    import io

    import numpy as np
    from PIL import Image

    image = np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=np.int16)
    part = image[: max(1, image.shape[0] - STATUS_BAR)]
    return None if (part == part[0, 0]).all() else part


def looks_same(a: "np.ndarray", b: "np.ndarray") -> bool:
    """Two pictures differ in at most ``CHANGED_FRACTION`` of their pixels by more than ``CHANGED_LEVELS``."""
    if a.shape != b.shape:
        return False
    changed = (abs(a - b) > CHANGED_LEVELS).any(axis=-1)
    return float(changed.mean()) <= CHANGED_FRACTION
