"""Runs ``biped view`` in a subprocess, as a user would, and stops it as Ctrl-C would."""

from __future__ import annotations

import contextlib
import os
import re
import signal
import socket
import subprocess
import sys
import threading
import time
import urllib.request
from typing import Iterator

SERVING = re.compile(r"biped view: serving (http://\S+)")
START_TIMEOUT = 60.0  # s; the first run in a fresh installation also compiles the kernel


def free_port(host: str = "127.0.0.1") -> int:
    """A TCP port nothing listens on right now."""
    with socket.socket() as sock:
        sock.bind((host, 0))
        return sock.getsockname()[1]


class ViewerProcess:
    """A running ``python -m biped view ...``; its output is collected on a thread.

    Attributes:
      proc: the process (its own process group).
      url: the URL it printed.
      started_s: s from starting the process to the printed URL.
    """

    def __init__(self, *args: str):
        env = dict(os.environ, PYTHONUNBUFFERED="1")
        self.t0 = time.monotonic()
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "biped", "view", *map(str, args)],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            env=env,
            start_new_session=True,
        )
        self.stdout: list[str] = []
        self.stderr: list[str] = []
        self._url_seen = threading.Event()
        self._readers = [
            threading.Thread(target=self._read, args=(self.proc.stdout, self.stdout), daemon=True),
            threading.Thread(target=self._read, args=(self.proc.stderr, self.stderr), daemon=True),
        ]
        for reader in self._readers:
            reader.start()
        self.url: str | None = None
        self.started_s: float | None = None

    def _read(self, stream, lines: list[str]) -> None:
        for line in stream:
            lines.append(line)
            match = SERVING.search(line)
            if match and self.url is None:
                self.url, self.started_s = match.group(1), time.monotonic() - self.t0
                self._url_seen.set()

    def wait_url(self, timeout: float = START_TIMEOUT) -> str:
        """The URL, once printed; AssertionError if the process ended first."""
        deadline = time.monotonic() + timeout
        while not self._url_seen.wait(0.05):
            if self.proc.poll() is not None or time.monotonic() > deadline:
                if self.proc.poll() is None:
                    self.stop()
                raise AssertionError(f"biped view printed no URL; stdout: {''.join(self.stdout)} stderr: {''.join(self.stderr)}")
        return self.url

    def wait_page(self, timeout: float = START_TIMEOUT) -> float:
        """Polls the page until it answers 200; returns s from the process start."""
        url = self.wait_url(timeout)
        deadline = time.monotonic() + timeout
        while True:
            try:
                with urllib.request.urlopen(url, timeout=5) as response:
                    if response.status == 200:
                        return time.monotonic() - self.t0
            except OSError:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.02)

    def stop(self, sig: int = signal.SIGINT, timeout: float = 20.0) -> tuple[int, float]:
        """Sends ``sig`` to the process; returns its exit code and the s it took to exit."""
        t = time.monotonic()
        self.proc.send_signal(sig)
        try:
            code = self.proc.wait(timeout)
        except subprocess.TimeoutExpired:
            os.killpg(self.proc.pid, signal.SIGKILL)
            self.proc.wait()
            raise
        for reader in self._readers:
            reader.join(5)
        return code, time.monotonic() - t

    def group_alive(self) -> bool:
        """Whether any process of its process group is left (children it started included)."""
        try:
            os.killpg(self.proc.pid, 0)
        except ProcessLookupError:
            return False
        return True


@contextlib.contextmanager
def running_viewer(*args: str) -> Iterator[ViewerProcess]:
    """``biped view ARGS`` for the duration of the block, stopped with SIGINT (then SIGKILL) after."""
    viewer = ViewerProcess(*args)
    try:
        yield viewer
    finally:
        if viewer.proc.poll() is None:
            try:
                viewer.stop(signal.SIGINT)
            except subprocess.TimeoutExpired:
                pass
        if viewer.group_alive():
            os.killpg(viewer.proc.pid, signal.SIGKILL)
