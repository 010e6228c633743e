"""Writing the files biped leaves: one safe, atomic writer for every run file.

Every file biped writes into a folder the user named (``best.json``,
``summary.json``, ``report.html``, CSV tables, figures, animations, ``.npz``
trajectories, gains files) goes through :func:`atomic_open`:

* the bytes go to a temporary file **in the same folder**, created with
  ``O_CREAT | O_EXCL | O_NOFOLLOW`` under a random name: a link planted at a
  guessable temporary name (the old ``best.json.tmp``) can neither be
  followed nor reused, so nothing outside the folder is ever written;
* the file is flushed and ``fsync``-ed, then renamed over the target with
  ``os.replace`` (atomic: a reader or a kill sees the old file or the new
  one, never half of one), and the folder is ``fsync``-ed so the rename
  survives a power cut;
* a target that is itself a symbolic link is refused with one
  :class:`~biped.errors.BipedError` line: biped does not decide for the user
  whether the link or what it points at was meant;
* on any error (a full disk, a kill) the temporary file is removed and the
  target is left as it was; the ``OSError`` reaches the caller, which says
  what is kept and how to go on.
"""

from __future__ import annotations

import contextlib
import os
import secrets
import stat
from pathlib import Path
from typing import IO, Any, Iterator

from biped.errors import BipedError

_FLAGS = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_CLOEXEC", 0)


def check_target(path: str | os.PathLike) -> Path:
    """``path`` as a Path, if writing it replaces no symbolic link.

    Raises:
      BipedError: if ``path`` is a symbolic link (to anything, dangling included).
    """
    path = Path(path)
    try:
        info = os.lstat(path)
    except FileNotFoundError:
        return path
    except OSError:
        return path  # an unreadable parent: the write itself names it
    if stat.S_ISLNK(info.st_mode):
        raise BipedError(
            f"{path} is a symbolic link (to {os.readlink(path)}); biped writes only plain files: "
            "remove the link or write into another folder"
        )
    return path


@contextlib.contextmanager
def atomic_open(path: str | os.PathLike, mode: str = "wb", *, encoding: str | None = None,
                newline: str | None = None) -> Iterator[IO[Any]]:  # fmt: skip
    """A file to write ``path`` through, renamed over ``path`` when the block ends without an error.

    Args:
      path: the file to write; its folder must exist.
      mode: ``"wb"`` (bytes) or ``"w"`` (text).
      encoding: for text, default UTF-8.
      newline: for text, as :func:`open`'s (``""`` for the csv module).

    Raises:
      BipedError: if ``path`` is a symbolic link.
      OSError: if the folder cannot be written (a full disk, no permission).
    """
    if mode not in ("w", "wb"):
        raise ValueError(f"atomic_open writes with mode 'w' or 'wb', not {mode!r}")
    path = check_target(path)
    folder = path.parent
    tmp = folder / f".{path.name}.{secrets.token_hex(8)}.tmp"
    fd = os.open(tmp, _FLAGS, 0o666)  # the umask applies, as for open()
    try:
        kwargs = {} if mode == "wb" else {"encoding": encoding or "utf-8", "newline": newline}
        with os.fdopen(fd, mode, **kwargs) as stream:
            fd = -1  # the stream owns it now
            yield stream
            stream.flush()
            os.fsync(stream.fileno())
        check_target(path)  # a link planted while the file was written is refused too
        os.replace(tmp, path)
    except BaseException:
        if fd >= 0:
            os.close(fd)
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
    _sync_folder(folder)


def _sync_folder(folder: Path) -> None:
    """Makes a rename in ``folder`` durable; a file system that cannot sync a folder is fine."""
    try:
        fd = os.open(folder, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """Writes ``data`` to ``path`` through :func:`atomic_open`; returns the path."""
    with atomic_open(path, "wb") as stream:
        stream.write(data)
    return Path(path)


def write_text(path: str | os.PathLike, text: str) -> Path:
    """Writes ``text`` (UTF-8) to ``path`` through :func:`atomic_open`; returns the path."""
    with atomic_open(path, "w") as stream:
        stream.write(text)
    return Path(path)


def save_figure(fig: Any, path: str | os.PathLike, **kwargs: Any) -> Path:
    """``fig.savefig`` through :func:`atomic_open`, the format taken from the file name (``.png``)."""
    path = Path(path)
    kwargs.setdefault("format", path.suffix.lstrip(".").lower() or "png")
    with atomic_open(path, "wb") as stream:
        fig.savefig(stream, **kwargs)
    return path


def command_line(script: str, argv: list[str] | tuple[str, ...], *, drop: str) -> str:
    """``python SCRIPT ARGV...`` as a shell line, without the option ``drop`` and its value (where the
    result was written, which reproducing it does not need)."""
    import shlex

    args, skip = [], False
    for arg in argv:
        if skip:
            skip = False
        elif arg == drop:
            skip = True
        elif not arg.startswith(drop + "="):
            args.append(arg)
    return shlex.join(["python", script, *args])


def biped_version() -> str:
    """The installed biped's version (``unknown`` for a source tree that is not installed)."""
    from importlib import metadata

    try:
        return metadata.version("biped")
    except metadata.PackageNotFoundError:
        return "unknown"


def results_document(result: Any, *, command: str) -> dict[str, Any]:
    """A measured result with its provenance, the shape the documentation's results pages render
    (``docs/results/*.json``): the command that reproduces it, when, with which biped, on how many
    CPUs and how loaded (the 1, 5 and 15 min load averages), and the result itself."""
    import datetime

    return {
        "command": command,
        "measured": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
        "biped_version": biped_version(),
        "cpus": os.cpu_count(),
        "load_average": [round(v, 1) for v in os.getloadavg()],
        "result": result,
    }
