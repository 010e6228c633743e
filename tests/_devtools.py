"""Headless Chromium for the browser tests: :mod:`biped.viewer.browser`, with the tests' Chromium.

MuJoCo Studio's web viewer keeps drawing with WebGL long after it loaded, so
its tests need a live page: :func:`open_page` is
:func:`biped.viewer.browser.open_page` with the Chromium that
:func:`tests._browser.chromium` finds (or installs, or skips the test for)::

    from _devtools import open_page

    with open_page(url, (800, 600)) as page:      # skips the test, with the reason, without Chromium
        page.wait("document.readyState === 'complete'")
        page.call("Input.dispatchKeyEvent", type="keyDown", key=" ", code="Space", windowsVirtualKeyCode=32, text=" ")
        page.screenshot(tmp_path / "after.png")

The browser and every helper process it started are stopped after the block.
"""

from __future__ import annotations

import contextlib
from typing import Iterator

from _browser import chromium

from biped.viewer.browser import Page
from biped.viewer.browser import open_page as _open_page


@contextlib.contextmanager
def open_page(url: str, size: tuple[int, int] = (1200, 800), *, executable: str | None = None) -> Iterator[Page]:
    """Headless Chromium showing ``url`` at ``size`` (CSS px, scale 1) for the block; see biped.viewer.browser."""
    with _open_page(url, size, executable=executable or chromium()) as page:
        yield page
