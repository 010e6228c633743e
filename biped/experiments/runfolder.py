"""A run folder: what one learning run leaves on disk, and the rules for reusing it.

Every command that writes a run (``biped learn``; each run of ``biped sweep``
and ``biped compare``) writes one folder through :class:`RunFolder`::

    DIR/config.toml      every setting of the run (biped learn --config DIR/config.toml reproduces it)
    DIR/journal.sqlite   every evaluation, committed as it is known; its meta table holds the
                         run's identity: every input that decides its result (the settings,
                         the start gains' values, the biped version) and a digest of the source
                         of every module that defines a score (biped.experiments.identity)
    DIR/best.json        the best gains, their fitness, summary and verdict, the start, the optimizer's message
    DIR/.lock            held (flock) by the process running the run, removed when it ends

The rules:

* **Atomic start.**  A run's ``config.toml`` and its journal (with the
  identity in it) are written to temporary names and renamed into place,
  the journal last: a folder either holds a whole started run or none, also
  after a kill or a full disk in the middle.  Everything is validated before
  anything is written.
* **A folder holding no evaluation is reusable.**  ``--out DIR`` starts a
  new run where a journal holds no evaluation (a start that failed); a
  journal with evaluations is a run, and starting another one there is an
  error that says how to resume it.
* **Resume trusts contents, not names.**  Resuming compares the run's
  identity with the journal's and names the first difference (an edited
  ``config.toml`` or start gains file, another biped version), and the
  digests of the scoring modules, naming each module whose source changed.
* **One process per folder.**  The run holds ``DIR/.lock``; a second process
  gets a one-line error naming the first one's pid, not a database clash.
  The lock goes with the process, however it ends; a run that ends removes
  the file too (a finished folder holds only the files listed above it and
  the results), and a process that locked a file removed meanwhile tries again.
* :meth:`RunFolder.state` tells a sweep or a comparison whether a run is
  ``"new"``, to ``"resume"`` or ``"done"`` (it has a ``best.json``), before
  any learning starts, so a clash stops a long study at once.
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import json
import os
from pathlib import Path
from typing import Any, Iterator, Mapping, Sequence

from biped.errors import BipedError
from biped.experiments import identity as scoring
from biped.experiments.journal import JOURNAL_NAME, Journal
from biped.outputs import check_target, write_text

CONFIG_NAME = "config.toml"
BEST_NAME = "best.json"
LOCK_NAME = ".lock"
#: The journal meta key that holds a run's identity.
IDENTITY_KEY = "config"
#: The journal meta key that holds the scoring modules' digests (biped.experiments.identity).
SCORE_KEY = "score_modules"


def identity_of(tables: Mapping[str, Any]) -> dict[str, Any]:
    """``tables`` as the journal stores and compares them (JSON-normalised: tuples become lists)."""
    return json.loads(json.dumps(tables))


def differences(stored: Any, current: Any, path: tuple = ()) -> list[str]:
    """The leaves where two identities differ, as ``"[table] key: <in the run> in the run, <now> now"`` lines."""
    if isinstance(stored, dict) and isinstance(current, dict):
        out = []
        for key in sorted(set(stored) | set(current), key=str):
            if key not in stored:
                out.append(f"{_where(path + (key,))}: absent in the run, {current[key]!r} now")
            elif key not in current:
                out.append(f"{_where(path + (key,))}: {stored[key]!r} in the run, absent now")
            else:
                out += differences(stored[key], current[key], path + (key,))
        return out
    return [] if stored == current else [f"{_where(path)}: {stored!r} in the run, {current!r} now"]


def _where(path: tuple) -> str:
    if not path:
        return "the settings"
    if len(path) == 1:
        return str(path[0])
    return f"[{path[0]}] " + ".".join(str(p) for p in path[1:])


class RunFolder:
    """The files of one run (see the module docstring).

    Args:
      path: the folder (it need not exist yet).
    """

    def __init__(self, path: str | Path):
        self.path = Path(path)

    def __repr__(self) -> str:
        return f"RunFolder({str(self.path)!r})"

    @property
    def journal_path(self) -> Path:
        return self.path / JOURNAL_NAME

    @property
    def config_path(self) -> Path:
        return self.path / CONFIG_NAME

    @property
    def best_path(self) -> Path:
        return self.path / BEST_NAME

    def holds_run(self) -> bool:
        """True if a run with at least one evaluation was started here."""
        if not self.journal_path.exists():
            return False
        with Journal(self.journal_path, readonly=True, verify=False) as journal:
            return len(journal) > 0

    def is_done(self) -> bool:
        """True if a run finished here (it has a ``best.json``)."""
        return self.best_path.is_file()

    def state(self, identity: Mapping[str, Any], *, clash: str) -> str:
        """``"new"``, ``"resume"`` or ``"done"`` for a run of ``identity`` in this folder.

        Args:
          identity: the inputs that decide the run's result.
          clash: the start of the error message if the folder holds a run of other inputs.

        Raises:
          BipedError: ``clash`` and the first difference, if the folder holds a run with another identity.
        """
        if not self.holds_run():
            return "new"
        with Journal(self.journal_path, readonly=True, verify=False) as journal:
            stored = journal.get_meta(IDENTITY_KEY)
            scored = journal.get_meta(SCORE_KEY)
        diff = differences(stored, identity_of(identity))
        if diff:
            raise BipedError(f"{clash} ({diff[0]})")
        if self.is_done():
            return "done"  # a finished run's result is fixed: read back, whatever scores today
        self._check_scoring(scored)
        return "resume"

    def _check_scoring(self, stored: Any) -> None:
        """Raises BipedError naming the scoring modules whose source changed since the run started."""
        if not isinstance(stored, dict):
            raise BipedError(
                f"{self.path} was started by a biped that did not record the source of its scoring modules, so a "
                "resume could mix two definitions of the score; start a new run with another --out"
            )
        changed = scoring.changed_modules(stored, scoring.score_digests())
        if changed:
            raise BipedError(
                f"{self.path} was scored by other code than this biped's ({', '.join(changed)} changed since the run "
                "started), so a resume would mix two definitions of the score; start a new run with another --out"
            )

    def check_start(self, *, resume: bool) -> None:
        """Raises BipedError if a new run cannot start here (``resume`` False) or there is none to resume."""
        if self.path.exists() and not self.path.is_dir():
            raise BipedError(f"--out {self.path} is a file; give a folder")
        if self.holds_run() and not resume:
            raise BipedError(
                f"{self.path} already holds a learning run; resume it with --resume {self.path} or choose another --out"
            )
        if resume and not self.holds_run():
            raise BipedError(
                f"{self.path} holds no learning run to resume (no evaluation in {JOURNAL_NAME}); "
                f"start one with --out {self.path}"
            )

    @contextlib.contextmanager
    def lock(self) -> Iterator[None]:
        """Holds ``DIR/.lock`` (creating the folder) for as long as the block runs, and removes it after.

        Raises:
          BipedError: if another process holds it, naming its pid; or the folder cannot be created,
            or ``.lock`` is a symbolic link.
        """
        path = self.path / LOCK_NAME
        try:
            self.path.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise BipedError(f"cannot use the folder {self.path}: {exc.strerror or exc}") from None
        fd = self._lock_file(path)
        try:
            os.ftruncate(fd, 0)
            os.pwrite(fd, str(os.getpid()).encode(), 0)
            yield
        finally:
            with contextlib.suppress(OSError):
                os.unlink(path)  # still held: a process that opened it meanwhile finds it gone and tries again
            os.close(fd)

    def _lock_file(self, path: Path) -> int:
        """An open descriptor of ``path``, flock-ed, that is still the file at ``path``."""
        flags = os.O_RDWR | os.O_CREAT | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_CLOEXEC", 0)
        while True:
            try:
                fd = os.open(path, flags, 0o644)
            except OSError as exc:
                if exc.errno == errno.ELOOP:
                    raise BipedError(f"{path} is a symbolic link; remove it (biped keeps its lock there)") from None
                raise BipedError(f"cannot use the folder {self.path}: {exc.strerror or exc}") from None
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                holder = os.pread(fd, 32, 0).decode(errors="replace").strip() or "another process"
                os.close(fd)
                raise BipedError(
                    f"{self.path} is in use by biped (pid {holder}); wait for it to finish, or use another folder"
                ) from None
            try:
                current = os.stat(path, follow_symlinks=False)
            except FileNotFoundError:
                current = None
            held = os.fstat(fd)
            if current is not None and (current.st_dev, current.st_ino) == (held.st_dev, held.st_ino):
                return fd
            os.close(fd)  # the run that held it ended and removed it: lock the new one

    def open(self, identity: Mapping[str, Any], config_toml: str, *, resume: bool, names: Sequence[str] | None = None) -> Journal:
        """Starts or resumes the run: checks the folder, writes ``config.toml`` and the journal, returns it open.

        Call it while holding :meth:`lock`.

        Args:
          identity: the inputs that decide the run's result (stored in a new
            journal, compared with a resumed one's).
          config_toml: the text of ``config.toml``.
          resume: the run is being resumed.
          names: the journal's variable names (default: the 13 gains).

        Raises:
          BipedError: see :meth:`check_start`; or the journal holds a run of other inputs.
        """
        self.check_start(resume=resume)
        kwargs = {} if names is None else {"names": names}
        identity = identity_of(identity)
        if not resume:
            self._create(identity, config_toml, kwargs)
        journal = Journal(self.journal_path, **kwargs)
        try:
            stored = journal.get_meta(IDENTITY_KEY)
            diff = differences(stored, identity) if stored is not None else ["no identity"]
            if diff:
                raise BipedError(
                    f"{self.path} was started with other inputs than these ({diff[0]}); resume it with its own "
                    f"{CONFIG_NAME} and start gains as they were, or start a new run with another --out"
                )
            self._check_scoring(journal.get_meta(SCORE_KEY))
        except BaseException:
            journal.close()
            raise
        return journal

    def _create(self, identity: Mapping[str, Any], config_toml: str, kwargs: Mapping[str, Any]) -> None:
        """Writes config.toml and an empty journal holding ``identity``, each renamed into place."""
        tmp_journal = self.path / f".{JOURNAL_NAME}.part"
        try:
            for stale in (tmp_journal, tmp_journal.with_name(tmp_journal.name + "-wal"),
                          tmp_journal.with_name(tmp_journal.name + "-shm")):  # fmt: skip
                stale.unlink(missing_ok=True)
            with Journal(tmp_journal, **kwargs) as journal:
                journal.set_meta(IDENTITY_KEY, identity)
                journal.set_meta(SCORE_KEY, scoring.score_digests())
            for old in (self.journal_path.with_name(JOURNAL_NAME + "-wal"), self.journal_path.with_name(JOURNAL_NAME + "-shm")):
                old.unlink(missing_ok=True)  # an empty journal's side files, from a start that failed
            write_text(self.config_path, config_toml)
            check_target(self.journal_path)
            os.replace(tmp_journal, self.journal_path)
        except (OSError, BipedError) as exc:
            for tmp in (tmp_journal, tmp_journal.with_name(tmp_journal.name + "-wal"), tmp_journal.with_name(tmp_journal.name + "-shm")):
                tmp.unlink(missing_ok=True)
            if isinstance(exc, BipedError) and "symbolic link" in str(exc):
                raise
            reason = exc.strerror if isinstance(exc, OSError) else "the disk refused its journal"
            raise BipedError(f"cannot start a run in {self.path} ({reason or exc}); nothing was started: "
                             "free space (or fix the folder) and run the command again") from None  # fmt: skip

    def rows(self) -> list[dict[str, Any]]:
        """Every journaled evaluation, in order (see :meth:`Journal.rows`)."""
        with Journal(self.journal_path, readonly=True, verify=False) as journal:
            return list(journal.rows())  # each row checked as it is read

    def write_best(self, best: Mapping[str, Any]) -> Path:
        """Writes ``best.json`` atomically."""
        from biped.experiments.artifacts import write_json

        write_json(self.best_path, best)
        return self.best_path

    def read_best(self) -> dict[str, Any]:
        """The run's ``best.json``, or a BipedError naming what is missing."""
        from biped.inputs import MAX_GAINS_BYTES, parse_json, read_text

        path = self.best_path
        if not path.is_file():
            raise BipedError(f"{self.path} holds no finished learning run (no {BEST_NAME})")
        best = parse_json(read_text(path, what="run result", max_bytes=MAX_GAINS_BYTES), source=str(path))
        missing = [k for k in ("gains", "fitness", "summary", "weights") if k not in best] if isinstance(best, dict) else ["all"]
        if missing:
            raise BipedError(f"{path} is not a best.json written by biped learn (it lacks {missing[0]!r})")
        for key in ("fitness", "summary"):
            if not isinstance(best[key], dict):
                raise BipedError(f"{path} is not a best.json written by biped learn (its {key!r} is not a table)")
        return best
