"""Which processes are still running, read from Linux's /proc (for tests that kill things)."""

from __future__ import annotations

import os
import signal
import time
from pathlib import Path

HAVE_PROC = Path("/proc/self/stat").exists()


def _stat(pid: int) -> tuple[int, int, str, int] | None:
    """(ppid, pgrp, state, start time in clock ticks) of ``pid``, None if it does not exist."""
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
    except (FileNotFoundError, ProcessLookupError):
        return None
    fields = text.rsplit(")", 1)[1].split()
    return int(fields[1]), int(fields[2]), fields[0], int(fields[19])


def _processes() -> dict[int, tuple[int, int, str, int]]:
    out = {}
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            stat = _stat(int(entry))
            if stat is not None:
                out[int(entry)] = stat
    return out


def descendants(root: int) -> set[tuple[int, int]]:
    """(pid, start time) of every live process below ``root``."""
    table = _processes()
    found, frontier = set(), [root]
    while frontier:
        parent = frontier.pop()
        for pid, (ppid, _, state, start) in table.items():
            if ppid == parent and state != "Z" and (pid, start) not in found:
                found.add((pid, start))
                frontier.append(pid)
    return found


def still_running(started: set[tuple[int, int]], *, group: int | None = None) -> list[int]:
    """The live (not zombie) processes among ``started``, and of process group ``group``."""
    table = _processes()
    alive = {pid for pid, start in started if pid in table and table[pid][3] == start and table[pid][2] != "Z"}
    if group is not None:
        alive |= {pid for pid, (_, pgrp, state, _) in table.items() if pgrp == group and state != "Z"}
    return sorted(alive)


def describe(pids: list[int]) -> str:
    lines = []
    for pid in pids:
        try:
            command = Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ")[:150].decode()
            lines.append(f"{pid}: {command}")
        except OSError:
            lines.append(f"{pid}: (gone)")
    return "\n".join(lines)


def wait_until_gone(started: set[tuple[int, int]], *, within: float, group: int | None = None) -> str:
    """Waits up to ``within`` s for the processes to end; describes (and kills) those that did not."""
    deadline = time.monotonic() + within
    while (left := still_running(started, group=group)) and time.monotonic() < deadline:
        time.sleep(0.05)
    description = describe(left)
    for pid in left:  # a failing test must not leave them running either
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    return description
