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
  JSON and TOML nested deeper than :data:`MAX_NESTING` are refused;
* a TOML or JSON file may start with a UTF-8 byte-order mark (Windows editors write one);
* a key given twice in one JSON object is refused (JSON readers keep the last without a word).

Files of a run folder (``biped report``, ``biped view --replay``) are read with
``within=FOLDER``: a symbolic link that leads out of that folder is refused
(a ``learning_curve.png`` planted as a link to ``/etc/passwd`` or to
``/proc/self/environ`` never reaches a report), and so is anything under
``/proc``, ``/sys`` or ``/dev`` (procfs files claim to be regular and empty).
Each kind of file has its size bound below, checked with ``fstat`` before a
byte is read, so a 1 GB sparse GIF is refused at once.  A ``.npz`` is read
by :func:`load_npz`, which checks every array's header (its shape and dtype)
against the bound before anything is allocated.
"""

from __future__ import annotations

import errno
import json
import math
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
#: Largest JSON result of a run folder read (bytes): best.json ~3 KB, a
#: robustness.json or analysis.json of a fine grid ~1 MB.
MAX_RESULT_BYTES = 1 << 26  # 64 MiB
#: Largest CSV table of a run folder read (bytes): a sweep.csv or runs.csv
#: has one ~300-byte row per run.
MAX_TABLE_BYTES = 1 << 26  # 64 MiB
#: Largest image a report embeds (PNG or GIF, bytes): a figure is ~100 KB,
#: the longest animation biped writes (biped.viz.animation) ~20 MB.
MAX_IMAGE_BYTES = 1 << 26  # 64 MiB
#: Deepest nesting of arrays and tables accepted in JSON and TOML: biped's
#: own files nest at most 5 deep.
MAX_NESTING = 64
#: Folders whose files are not files: procfs, sysfs and devices.
_PSEUDO_ROOTS = ("/proc", "/sys", "/dev")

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


def confined(path: str | os.PathLike, within: str | os.PathLike, *, what: str) -> Path:
    """``path`` with its symbolic links resolved, if that stays inside the folder ``within``.

    Args:
      path: a file of the folder (it need not exist).
      within: the folder (a run folder) it must stay in; itself may be a link.
      what: what the file is to the user, for messages.

    Raises:
      BipedError: if ``path`` leads out of ``within`` or into /proc, /sys or /dev.
    """
    real, root = os.path.realpath(path), os.path.realpath(within)
    if any(real == p or real.startswith(p + os.sep) for p in _PSEUDO_ROOTS):
        raise BipedError(f"{what} {path} leads to {real}, which is not a file; remove it or replace it by the file")
    if os.path.commonpath([real, root]) != root:
        raise BipedError(
            f"{what} {path} is a link that leads out of {within} (to {real}); biped reads only the folder's own "
            "files: remove the link or replace it by the file"
        )
    return Path(real)


def blocking_file(path: str | os.PathLike) -> Path | None:
    """The file that a part of ``path`` before its last name is (``a.toml`` of ``a.toml/x.png``), or None.

    A path under a file can neither be read nor written (``Not a directory``);
    the message names that file, the reason a user can fix.
    """
    for above in Path(path).parents:
        if os.path.lexists(above):
            return None if os.path.isdir(above) else above
    return None


def check_path(path: Any, what: str) -> Path:
    """``path`` as a Path if it is a str or an ``os.PathLike`` (not empty), else one BipedError line naming ``what``.

    ``Path(None)``, ``Path({})`` and ``os.stat(5)`` were Python's own TypeErrors ("expected str, bytes or
    os.PathLike object"), or read file descriptor 5, from the Python API's path arguments.
    """
    if isinstance(path, bool) or not isinstance(path, (str, os.PathLike)):
        raise BipedError(f"{what} must be a path (a str or a pathlib.Path), got {type(path).__name__} "
                         f"{' '.join(repr(path).split())!s:.40}")
    if not os.fspath(path).strip():
        raise BipedError(f"{what} is empty; give a path")
    return Path(path)


def check_examinable(path: str | os.PathLike, what: str) -> Path:
    """``path`` as a Path, if the system can look it up (it need not exist), else one BipedError line.

    ``Path.exists()``, ``is_file()`` and ``is_dir()`` return False for a missing path but raise
    for one the system refuses to look up: a name longer than the file system allows
    (``File name too long``), a loop of symbolic links, a folder it may not enter.  Whoever
    tests a user's path with them calls this first; ``what`` is how the user gave it (``--screenshot``).
    """
    check_path(path, what)
    try:
        os.stat(path)
    except (FileNotFoundError, NotADirectoryError):  # missing, or under a file: the caller's own messages
        pass
    except OSError as exc:
        fix = ("give a shorter name (the file system allows 255 bytes a name)" if exc.errno == errno.ENAMETOOLONG
               else "give another path")
        raise BipedError(f"{what} {os.fspath(path)} cannot be examined ({exc.strerror or exc}); {fix}") from None
    return Path(path)


def read_bytes(path: str | os.PathLike, *, what: str, max_bytes: int, within: str | os.PathLike | None = None) -> bytes:
    """The contents of the regular file ``path``, at most ``max_bytes`` long.

    Args:
      path: the user's path.
      what: what the file is to the user ("gains file"), for messages.
      max_bytes: the largest size accepted.
      within: a folder ``path`` must stay in, links resolved (see :func:`confined`).

    Raises:
      BipedError: if ``path`` is missing, not a regular file (a FIFO, a
        device, a folder), larger than ``max_bytes``, unreadable, or leads
        out of ``within``.
    """
    path = check_path(path, what)
    if within is not None:
        check_path(within, f"the folder {what} must stay in")
    target = path if within is None else confined(path, within, what=what)
    nofollow = 0 if within is None else getattr(os, "O_NOFOLLOW", 0)  # the target as checked, not a link swapped in since
    try:
        fd = os.open(target, os.O_RDONLY | nofollow | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0))
    except FileNotFoundError:
        raise BipedError(f"{what} {path} does not exist; check the path") from None
    except IsADirectoryError:
        raise BipedError(f"{what} {path} is a folder; give a file") from None
    except NotADirectoryError:
        raise BipedError(f"{what} {path} lies inside the file {blocking_file(path)}, not a folder; check the path") from None
    except OSError as exc:
        if exc.errno == errno.ELOOP:
            raise BipedError(f"{what} {path} was replaced by a link while biped read it; run the command again") from None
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


def read_text(path: str | os.PathLike, *, what: str, max_bytes: int, within: str | os.PathLike | None = None) -> str:
    """:func:`read_bytes`, decoded as UTF-8.

    Raises:
      BipedError: as :func:`read_bytes`, or if the file is not UTF-8 text.
    """
    data = read_bytes(path, what=what, max_bytes=max_bytes, within=within)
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
    too_deep = f"{source} nests JSON arrays or objects too deeply (more than {MAX_NESTING} levels); is it the right file?"
    try:
        data = json.loads(text.removeprefix("\ufeff"), parse_constant=float, parse_int=_parse_int, object_pairs_hook=_object)
    except _DuplicateKey as exc:
        raise BipedError(f"{source} gives the key {exc.args[0]!r} twice in one object (JSON would keep the last, "
                         "silently); keep one of them") from None  # fmt: skip
    except json.JSONDecodeError as exc:
        raise BipedError(f"{source} is not valid JSON ({exc.msg} at line {exc.lineno}); fix the file") from None
    except RecursionError:
        raise BipedError(too_deep) from None
    if _depth(data) > MAX_NESTING:
        raise BipedError(too_deep)
    return data


class _DuplicateKey(Exception):
    """A key given twice in one JSON object (``{"ka1": 50, "ka1": 999}``)."""


def _object(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    """A JSON object as a dict, refusing a key given twice (json.loads would keep the last without a word)."""
    data = dict(pairs)
    if len(data) < len(pairs):
        seen = set()
        raise _DuplicateKey(next(k for k, _ in pairs if k in seen or seen.add(k)))
    return data


def _depth(data: Any) -> int:
    """How deep lists and dicts nest in ``data`` (0 for a scalar), without recursion."""
    deepest, stack = 0, [(data, 1)]
    while stack:
        value, level = stack.pop()
        children = value.values() if isinstance(value, dict) else value if isinstance(value, list) else None
        if children is None:
            continue
        deepest = max(deepest, level)
        if level <= MAX_NESTING:  # deeper is refused anyway
            stack.extend((child, level + 1) for child in children if isinstance(child, (dict, list)))
    return deepest


def _parse_int(text: str) -> int | float:
    # Python refuses int() of more than 4300 digits; such a number is out of range anyway.
    return int(text) if len(text) <= 300 else float(text)


def parse_toml(text: str, *, source: str) -> dict[str, Any]:
    """Parses TOML text from a user's file.

    A leading UTF-8 byte-order mark is skipped.

    Raises:
      BipedError: if the text is not TOML or is nested too deeply.
    """
    try:
        data = tomllib.loads(text.removeprefix("\ufeff"))
    except tomllib.TOMLDecodeError as exc:
        raise BipedError(f"{source} is not valid TOML: {exc}") from None
    except ValueError:  # tomllib's int() of more than 4300 digits
        raise BipedError(f"{source} holds a number too long to read; give a plain decimal such as 1.5") from None
    except RecursionError:
        raise BipedError(f"{source} nests TOML arrays or tables too deeply to read; is it the right file?") from None
    if _depth(data) > MAX_NESTING:
        raise BipedError(f"{source} nests TOML arrays or tables too deeply (more than {MAX_NESTING} levels); is it the right file?")
    return data


def load_npz(data: bytes, *, source: str, max_bytes: int) -> dict[str, Any]:
    """The arrays of an ``.npz`` file's bytes, each header checked before its array is allocated.

    Every member must be a ``.npy`` array of a plain dtype (no objects, so no
    pickle), whose declared shape times item size fits both ``max_bytes``
    (all arrays together) and the bytes the member really holds: a header
    that declares 10**13 elements is refused without allocating them.

    Args:
      data: the file's contents.
      source: the file, for messages.
      max_bytes: the largest total of the arrays, bytes.

    Returns:
      name (without ``.npy``) -> array.

    Raises:
      BipedError: if the bytes are not such an archive, or it is too large.
    """
    import io
    import zipfile

    import numpy as np

    fmt = np.lib.format
    arrays: dict[str, Any] = {}
    try:
        with zipfile.ZipFile(io.BytesIO(data)) as archive:
            members, total = [], 0
            for member in archive.infolist():
                if not member.filename.endswith(".npy"):
                    raise BipedError(f"{source} holds {member.filename!r}, which is not an array; is it the right file?")
                with archive.open(member) as stream:
                    version = fmt.read_magic(stream)
                    reader = fmt.read_array_header_1_0 if version == (1, 0) else fmt.read_array_header_2_0
                    shape, _, dtype = reader(stream, max_header_size=10_000)
                    header = stream.tell()
                if dtype.hasobject:
                    raise BipedError(f"{source} holds Python objects ({member.filename}); biped reads plain arrays only")
                size = math.prod(shape) * dtype.itemsize
                total += size
                if size > member.file_size - header or total > max_bytes:
                    raise BipedError(
                        f"{source}: its array {member.filename[:-4]!r} declares shape {shape} of {dtype} "
                        f"({_size_text(size)}), more than the file holds or the {_size_text(max_bytes)} allowed; "
                        "is it the right file?"
                    )
                members.append(member.filename)
            for name in members:
                with archive.open(name) as stream:
                    arrays[name[:-4]] = fmt.read_array(stream, allow_pickle=False)
    except BipedError:
        raise
    except (zipfile.BadZipFile, ValueError, OSError, EOFError, KeyError, TypeError) as exc:
        reason = " ".join(str(exc).split())[:120] or type(exc).__name__
        raise BipedError(f"{source} is not an array file written by biped ({type(exc).__name__}: {reason})") from None
    return arrays
