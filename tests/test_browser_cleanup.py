"""A kill -9 of a biped process that drives headless Chromium leaves no Chromium running."""

import os
import shutil
import signal
import subprocess
import sys
import time

import pytest

pytestmark = [pytest.mark.browser, pytest.mark.skipif(shutil.which("chromium") is None, reason="no chromium")]

_SCRIPT = """
import sys, time
from biped.viewer.browser import open_page
with open_page("about:blank"):
    print("open", flush=True)
    time.sleep(120)
"""


def _chromium_pids_with(marker: str) -> list[int]:
    pids = []
    for pid in filter(str.isdigit, os.listdir("/proc")):
        try:
            with open(f"/proc/{pid}/cmdline", "rb") as f:
                cmd = f.read().decode(errors="replace")
        except OSError:
            continue
        if "chromium" in cmd and marker in cmd:
            pids.append(int(pid))
    return pids


def test_kill_9_of_the_driver_takes_chromium_with_it(tmp_path):
    env = {**os.environ, "TMPDIR": str(tmp_path)}  # the browser's profile folder names this test's tmp_path
    proc = subprocess.Popen([sys.executable, "-c", _SCRIPT], stdout=subprocess.PIPE, text=True, env=env)
    try:
        assert proc.stdout.readline().strip() == "open"
        assert _chromium_pids_with(str(tmp_path))  # it is running
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(10)
        deadline = time.monotonic() + 15
        while _chromium_pids_with(str(tmp_path)) and time.monotonic() < deadline:
            time.sleep(0.2)
        assert _chromium_pids_with(str(tmp_path)) == []
    finally:
        if proc.poll() is None:
            proc.kill()
        for pid in _chromium_pids_with(str(tmp_path)):
            os.kill(pid, signal.SIGKILL)
