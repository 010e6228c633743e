"""A run folder: what one learning run leaves on disk, and the rules for reusing it.

Every command that writes a run (``biped learn``; each run of ``biped sweep``
and ``biped compare``) writes one folder through :class:`RunFolder`::

    DIR/config.toml      every setting of the run (biped learn --config DIR/config.toml reproduces it)
    DIR/journal.sqlite   every evaluation, committed as it is known; its meta table holds the
                         run's identity: the settings that decide its result
    DIR/best.json        the best gains, their fitness, summary and verdict, the start, the optimizer's message

The rules:

* A folder holding a journal holds a run: starting another run there is an
  error that says how to resume it.
* Resuming needs a journal, and the same identity: the run's settings are
  compared with the journal's and a difference is an error.
* :meth:`RunFolder.state` tells a sweep or a comparison whether a run is
  ``"new"``, to ``"resume"`` or ``"done"`` (it has a ``best.json``), before
  any learning starts, so a clash stops a long study at once.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Mapping

from biped.errors import BipedError
from biped.experiments.journal import JOURNAL_NAME, Journal

CONFIG_NAME = "config.toml"
BEST_NAME = "best.json"
#: The journal meta key that holds a run's identity.
IDENTITY_KEY = "config"


def identity_of(tables: Mapping[str, Any]) -> dict[str, Any]:
    """``tables`` as the journal stores and compares them (JSON-normalised: tuples become lists)."""
    return json.loads(json.dumps(tables))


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
        """True if a run was started here (it has a journal)."""
        return self.journal_path.exists()

    def is_done(self) -> bool:
        """True if a run finished here (it has a ``best.json``)."""
        return self.best_path.is_file()

    def state(self, identity: Mapping[str, Any], *, clash: str) -> str:
        """``"new"``, ``"resume"`` or ``"done"`` for a run of ``identity`` in this folder.

        Args:
          identity: the settings that decide the run's result.
          clash: the error message if the folder holds a run of other settings.

        Raises:
          BipedError: ``clash``, if the folder holds a run with another identity.
        """
        if not self.holds_run():
            return "new"
        with Journal(self.journal_path) as journal:
            stored = journal.get_meta(IDENTITY_KEY)
        if stored is not None and stored != identity_of(identity):
            raise BipedError(clash)
        return "done" if self.is_done() else "resume"

    def check_start(self, *, resume: bool) -> None:
        """Raises BipedError if a new run cannot start here (``resume`` False) or there is none to resume."""
        if self.holds_run() and not resume:
            raise BipedError(
                f"{self.path} already holds a learning run; resume it with --resume {self.path} or choose another --out"
            )
        if resume and not self.holds_run():
            raise BipedError(
                f"{self.path} holds no learning run to resume (no {JOURNAL_NAME}); start one with --out {self.path}"
            )

    def open(self, identity: Mapping[str, Any], config_toml: str, *, resume: bool) -> Journal:
        """Starts or resumes the run: checks the folder, writes ``config.toml``, returns its open journal.

        Args:
          identity: the settings that decide the run's result (stored in a new
            journal, compared with a resumed one's).
          config_toml: the text of ``config.toml``.
          resume: the run is being resumed.

        Raises:
          BipedError: see :meth:`check_start`; or the journal holds a run of other settings.
        """
        self.check_start(resume=resume)
        self.path.mkdir(parents=True, exist_ok=True)
        journal = Journal(self.journal_path)
        try:
            stored = journal.get_meta(IDENTITY_KEY)
            if stored is None:
                journal.set_meta(IDENTITY_KEY, identity_of(identity))
            elif identity_of(identity) != stored:
                raise BipedError(
                    f"{self.path} was started with other settings than these; resume it with --resume {self.path} alone"
                )
            self.config_path.write_text(config_toml)
        except BaseException:
            journal.close()
            raise
        return journal

    def rows(self) -> list[dict[str, Any]]:
        """Every journaled evaluation, in order (see :meth:`Journal.rows`)."""
        with Journal(self.journal_path) as journal:
            return list(journal.rows())

    def write_best(self, best: Mapping[str, Any]) -> Path:
        """Writes ``best.json`` atomically."""
        from biped.experiments.artifacts import write_json

        write_json(self.best_path, best)
        return self.best_path

    def read_best(self) -> dict[str, Any]:
        """The run's ``best.json``, or a BipedError naming what is missing."""
        path = self.best_path
        if not path.is_file():
            raise BipedError(f"{self.path} holds no finished learning run (no {BEST_NAME})")
        try:
            best = json.loads(path.read_text())
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise BipedError(f"cannot read {path}: {exc}") from None
        missing = [k for k in ("gains", "fitness", "summary", "weights") if k not in best] if isinstance(best, dict) else ["all"]
        if missing:
            raise BipedError(f"{path} is not a best.json written by biped learn (it lacks {missing[0]!r})")
        return best
