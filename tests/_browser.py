"""A real browser for tests: headless Chromium, found (or installed) once, driven from the command line.

``chromium()`` finds a Chromium on PATH; where there is none and the tests
run as root with apt-get (CI), it installs Debian's ``chromium``; otherwise
the calling test is skipped with the reason.  ``screenshot`` writes a PNG of
a page, ``dump_dom`` returns the page's DOM after its scripts ran.  Each call
gets its own throw-away profile, so parallel calls (or another test run on the
same machine) never hand a page to each other's browser.

From the command line, the same code makes the screenshots for the docs::

    python tests/_browser.py runs/paper/report.html docs/report.png --size 1280,1800
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

_NAMES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")
_found: dict[str, str] = {}  # "path" or "skip" -> the binary or why there is none (once per session)
TIMEOUT = 120  # s, one page load and render; a hung browser fails the test instead of the suite


def _skip(reason: str):
    import pytest

    pytest.skip(reason)


def _which() -> str | None:
    return next((path for name in _NAMES if (path := shutil.which(name))), None)


def _install() -> str:
    """Installs Debian's chromium with apt-get; returns why not, or ""."""
    if os.name != "posix" or os.geteuid() != 0:
        return "no chromium on PATH, and installing it needs root (apt-get install chromium)"
    if shutil.which("apt-get") is None:
        return "no chromium on PATH, and no apt-get to install it with"
    env = dict(os.environ, DEBIAN_FRONTEND="noninteractive")

    def apt(*args: str) -> tuple[int, str]:
        try:
            proc = subprocess.run(["apt-get", *args], capture_output=True, text=True, env=env, timeout=1200)
        except (OSError, subprocess.TimeoutExpired) as exc:
            return 1, str(exc)
        return proc.returncode, (proc.stderr.strip().splitlines() or ["no output"])[-1]

    install = ("install", "-y", "-q", "-o", "DPkg::Lock::Timeout=600", "chromium")
    code, last = apt(*install)
    if code != 0:  # the package lists may be empty on a fresh machine
        apt("update", "-q")
        code, last = apt(*install)
    return "" if code == 0 else f"no chromium on PATH, and apt-get install chromium failed: {last}"


def chromium() -> str:
    """The path of a Chromium binary, installing Debian's where missing; skips the test if there can be none."""
    if not _found:
        path = _which()
        if path is None:
            reason = _install()
            path = _which() if not reason else None
            if path is None:
                _found["skip"] = reason or "apt-get installed chromium, but it is not on PATH"
        if path is not None:
            _found["path"] = path
    if "path" not in _found:
        _skip(_found["skip"])
    return _found["path"]


def _url(target: str | Path) -> str:
    text = str(target)
    if text.startswith(("file:", "http:", "https:", "data:")):
        return text
    return Path(text).resolve().as_uri()


def _run(args: list[str]) -> subprocess.CompletedProcess:
    with tempfile.TemporaryDirectory(prefix="biped-chromium-") as profile:
        command = [chromium(), "--headless=new", "--no-sandbox", "--disable-gpu", "--no-first-run",
                   "--disable-extensions", "--hide-scrollbars", f"--user-data-dir={profile}", *args]  # fmt: skip
        try:
            return subprocess.run(command, capture_output=True, text=True, timeout=TIMEOUT)
        except subprocess.TimeoutExpired:
            raise AssertionError(f"chromium did not finish within {TIMEOUT} s: {' '.join(command)}") from None


def screenshot(target: str | Path, png: str | Path, size: tuple[int, int] = (1280, 1600)) -> Path:
    """Renders a page (a URL or a file) headless and writes a ``size`` = (width, height) px screenshot to ``png``."""
    png = Path(png).resolve()
    png.unlink(missing_ok=True)
    proc = _run([f"--window-size={size[0]},{size[1]}", f"--screenshot={png}", _url(target)])
    if not png.is_file():
        raise AssertionError(f"chromium wrote no screenshot (exit {proc.returncode}): {proc.stderr[-2000:]}")
    return png


def dump_dom(target: str | Path) -> str:
    """The page's DOM as HTML after it loaded and its scripts ran."""
    proc = _run(["--dump-dom", _url(target)])
    if proc.returncode != 0 or "<html" not in proc.stdout:
        raise AssertionError(f"chromium dumped no DOM (exit {proc.returncode}): {proc.stderr[-2000:]}")
    return proc.stdout


if __name__ == "__main__":
    import argparse

    parser = argparse.ArgumentParser(description="Screenshot a page with headless Chromium, as the browser tests do.")
    parser.add_argument("page", help="an HTML file or a URL")
    parser.add_argument("png", help="the PNG to write")
    parser.add_argument("--size", default="1280,1600", help="WIDTH,HEIGHT in px (default 1280,1600)")
    args = parser.parse_args()
    width, height = (int(v) for v in args.size.split(","))
    try:
        print(f"wrote {screenshot(args.page, args.png, (width, height))}")
    except BaseException as exc:  # pytest's Skipped is a BaseException
        sys.exit(f"_browser.py: {exc}")
