"""Reading the files a user hands to biped: gains, configs, trajectories.

A user's path may name anything: a FIFO (reading it waits for a writer that
never comes), ``/dev/zero`` (endless), a 10 GB log, a binary file, JSON
nested a million levels deep, a number with 5000 digits.  Every reader of
user input goes through :func:`read_bytes` / :func:`read_text` and
:func:`parse_json` / :func:`parse_toml`, which turn each of these into one
:class:`~biped.errors.BipedError` line naming the file and the fix, before
anything is allocated or waited for:

* only regular files are read (opened without blocking, then checked with
  ``fstat`` on the open file, so nothing can be swapped in between);
* at most ``max_bytes`` are read (limits below, each far above any real
  file of its kind);
* text must be UTF-8;
* JSON numbers that overflow a float become ``inf`` (and are refused as not
  finite by whoever checks the value), integers of any length included;
  nesting deeper than Python's recursion limit is refused.
"""

from __future__ import annotations

import errno
import json
import os
import stat
import tomllib
from pathlib import Path
from typing import Any

from biped.errors import BipedError

#: Largest gains file read (bytes).  A gains file is ~400 bytes; a best.json
#: with its walk summary and fitness ~2 KB.
MAX_GAINS_BYTES = 1 << 20  # 1 MiB
#: Largest TOML config read (bytes); the shipped experiment is ~1 KB.
MAX_CONFIG_BYTES = 1 << 20  # 1 MiB
#: Largest trajectory (.npz) read, on disk and unpacked (bytes).  The longest
#: episode biped simulates (biped.sim.limits.MAX_TICKS, 200,000 ticks) saves
#: 36 float64 and 3 int8 values per tick: 58 MB unpacked.
MAX_TRAJECTORY_BYTES = 1 << 28  # 256 MiB

_KINDS = {
    stat.S_IFIFO: "a FIFO (named pipe)",
    stat.S_IFCHR: "a character device",
    stat.S_IFBLK: "a block device",
    stat.S_IFSOCK: "a socket",
    stat.S_IFDIR: "a folder",
}


def _size_text(n: int) -> str:
    for unit, size in (("GiB", 1 << 30), ("MiB", 1 << 20), ("KiB", 1 << 10)):
        if n >= size:
            return f"{n / size:.3g} {unit}"
    return f"{n} bytes"


def read_bytes(path: str | os.PathLike, *, what: str, max_bytes: int) -> bytes:
    """The contents of the regular file ``path``, at most ``max_bytes`` long.

    Args:
      path: the user's path.
      what: what the file is to the user ("gains file"), for messages.
      max_bytes: the largest size accepted.

    Raises:
      BipedError: if ``path`` is missing, not a regular file (a FIFO, a
        device, a folder), larger than ``max_bytes`` or unreadable.
    """
    path = Path(path)
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0))
    except FileNotFoundError:
        raise BipedError(f"{what} {path} does not exist; check the path") from None
    except IsADirectoryError:
        raise BipedError(f"{what} {path} is a folder; give a file") from None
    except OSError as exc:
        raise BipedError(f"cannot read {what} {path}: {exc.strerror}") from None
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            kind = _KINDS.get(stat.S_IFMT(info.st_mode), "not a regular file")
            raise BipedError(f"{what} {path} is {kind}, not a regular file; give the path of a file")
        if info.st_size > max_bytes:
            raise BipedError(
                f"{what} {path} is {_size_text(info.st_size)}, more than the {_size_text(max_bytes)} "
                f"a {what} may have; is it the right file?"
            )
        chunks, total = [], 0
        while True:  # the size may have grown since fstat: never read past the limit
            chunk = os.read(fd, min(1 << 20, max_bytes + 1 - total))
            if not chunk:
                break
            chunks.append(chunk)
            total += len(chunk)
            if total > max_bytes:
                raise BipedError(f"{what} {path} is more than the {_size_text(max_bytes)} a {what} may have")
        return b"".join(chunks)
    except OSError as exc:
        if exc.errno == errno.EISDIR:
            raise BipedError(f"{what} {path} is a folder; give a file") from None
        raise BipedError(f"cannot read {what} {path}: {exc.strerror}") from None
    finally:
        os.close(fd)


def read_text(path: str | os.PathLike, *, what: str, max_bytes: int) -> str:
    """:func:`read_bytes`, decoded as UTF-8.

    Raises:
      BipedError: as :func:`read_bytes`, or if the file is not UTF-8 text.
    """
    data = read_bytes(path, what=what, max_bytes=max_bytes)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise BipedError(
            f"{what} {path} is not UTF-8 text (byte {exc.start} is 0x{data[exc.start]:02x}); "
            "is it a binary file? save it as UTF-8"
        ) from None


def parse_json(text: str, *, source: str) -> Any:
    """Parses JSON text from a user's file.

    ``NaN``, ``Infinity`` and numbers beyond the float range (integers of
    any length included) become floats (``nan``, ``inf``), for the caller's
    finiteness check to name.

    Raises:
      BipedError: if the text is not JSON or is nested too deeply.
    """
    try:
        return json.loads(text, parse_constant=float, parse_int=_parse_int)
    except json.JSONDecodeError as exc:
        raise BipedError(f"{source} is not valid JSON ({exc.msg} at line {exc.lineno}); fix the file") from None
    except RecursionError:
        raise BipedError(f"{source} nests JSON arrays or objects too deeply to read; is it the right file?") from None


def _parse_int(text: str) -> int | float:
    # Python refuses int() of more than 4300 digits; such a number is out of range anyway.
    return int(text) if len(text) <= 300 else float(text)


def parse_toml(text: str, *, source: str) -> dict[str, Any]:
    """Parses TOML text from a user's file.

    Raises:
      BipedError: if the text is not TOML or is nested too deeply.
    """
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise BipedError(f"{source} is not valid TOML: {exc}") from None
    except ValueError:  # tomllib's int() of more than 4300 digits
        raise BipedError(f"{source} holds a number too long to read; give a plain decimal such as 1.5") from None
    except RecursionError:
        raise BipedError(f"{source} nests TOML arrays or tables too deeply to read; is it the right file?") from None
