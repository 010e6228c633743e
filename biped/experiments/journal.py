"""The run journal: every evaluation of a run, in an SQLite database.

Each evaluation is committed in its own transaction as soon as it is known,
so a run killed at any moment (Ctrl-C, ``kill -9``, a power cut of the
process) keeps every evaluation it finished.  Resuming replays the
optimiser from the start with the journal as a cache: the optimisers are
deterministic, so the replay asks for the same points in the same order, gets
the journaled values back without simulating, and carries on from the first
point the journal does not hold.  Nothing is repeated and nothing is lost.

A journal is checked when it is opened: SQLite's own ``quick_check`` (a
damaged page), and every row against its ``digest`` (a changed value): a
journal that fails either is refused with one line, never half-read.  Values
that are not finite are refused on the way in (SQLite would store NaN as
NULL): every fitness and summary biped computes is finite.

Schema (one database per run folder, ``journal.sqlite``)::

    meta(key TEXT PRIMARY KEY, value TEXT)          -- the run's identity, as JSON
    evaluations(
        seq INTEGER PRIMARY KEY AUTOINCREMENT,      -- evaluation order
        key BLOB UNIQUE,                            -- the variables vector's float64 bytes
        gains TEXT,                                 -- the variables by name, JSON
        F_l REAL, F_b REAL, F_e REAL, F_c REAL, F_f REAL, F_p REAL, F_v REAL, F_cot REAL, F_t REAL,
        steps INTEGER, fell INTEGER, distance_m REAL, balance_time_s REAL,
        summary TEXT,                               -- the walk summary, JSON
        wall_s REAL,                                -- seconds the evaluation took
        created_at REAL,                            -- Unix time it was journaled
        digest TEXT)                                -- SHA-256 of the row's results, checked on open
"""

from __future__ import annotations

import hashlib
import json
import math
import sqlite3
import time
from pathlib import Path
from typing import Any, Iterator, Sequence

import numpy as np

from biped.control.gains import NAMES
from biped.errors import BipedError
from biped.optimize.base import point_key

JOURNAL_NAME = "journal.sqlite"
_CRITERIA = ("F_l", "F_b", "F_e", "F_c", "F_f", "F_p", "F_v", "F_cot", "F_t")

_SCHEMA = """
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS evaluations (
    seq INTEGER PRIMARY KEY AUTOINCREMENT,
    key BLOB NOT NULL UNIQUE,
    gains TEXT NOT NULL,
    F_l REAL NOT NULL, F_b REAL NOT NULL, F_e REAL NOT NULL, F_c REAL NOT NULL,
    F_f REAL NOT NULL, F_p REAL NOT NULL, F_v REAL NOT NULL, F_cot REAL NOT NULL, F_t REAL NOT NULL,
    steps INTEGER NOT NULL, fell INTEGER NOT NULL, distance_m REAL NOT NULL, balance_time_s REAL NOT NULL,
    summary TEXT NOT NULL,
    wall_s REAL NOT NULL,
    created_at REAL NOT NULL,
    digest TEXT NOT NULL
);
"""

_COLUMNS = ("key", "gains", *_CRITERIA, "steps", "fell", "distance_m", "balance_time_s", "summary", "wall_s")

#: The journal key of a variables vector: its float64 bytes, with -0.0 read as 0.0.
vector_key = point_key


def _digest(row: Sequence[Any]) -> str:
    """SHA-256 of a row's columns (:data:`_COLUMNS`), each written exactly (floats by repr)."""
    h = hashlib.sha256()
    for value in row:
        h.update(value if isinstance(value, bytes) else repr(value).encode())
        h.update(b"\x00")
    return h.hexdigest()


def _finite(value: Any, what: str) -> float:
    value = float(value)
    if not math.isfinite(value):
        raise BipedError(f"an evaluation's {what} is {value!r}; a journal keeps finite values only (this is a bug in biped)")
    return value


class Journal:
    """An SQLite journal of evaluations; a context manager.

    Args:
      path: the database file (created with its folder if missing).
      names: the names of the variables vector's entries (default: the 13 gains).
      readonly: open an existing journal for reading only (nothing is created).

    Raises:
      BipedError: if the file is not a journal, was written by another version
        of biped, is damaged, or holds a row whose values were changed.
    """

    def __init__(self, path: str | Path, *, names: Sequence[str] = NAMES, readonly: bool = False):
        self.path = Path(path)
        self.names = tuple(names)
        try:
            if readonly:
                self._db = sqlite3.connect(f"file:{self.path}?mode=ro", uri=True, isolation_level=None)
            else:
                self.path.parent.mkdir(parents=True, exist_ok=True)
                self._db = sqlite3.connect(self.path, isolation_level=None)
                self._db.execute("PRAGMA journal_mode=WAL")
                self._db.execute("PRAGMA synchronous=NORMAL")  # durable against a killed process
            check = self._db.execute("PRAGMA quick_check").fetchone()[0]
            if check != "ok":
                raise BipedError(f"the journal {self.path} is damaged ({check}); its run cannot be trusted: "
                                 "start a new run in another folder")  # fmt: skip
            if not readonly:
                self._db.executescript(_SCHEMA)
        except sqlite3.Error as exc:
            raise BipedError(f"{self.path} is not a usable journal database ({exc}); remove it or pick another folder") from None
        except BaseException:
            self._db.close()
            raise
        self._cache: dict[bytes, dict[str, Any]] = {}
        try:
            rows = self._db.execute(f"SELECT seq, {', '.join(_COLUMNS)}, digest FROM evaluations ORDER BY seq").fetchall()
        except sqlite3.Error as exc:  # a journal written by another version of biped
            self._db.close()
            raise BipedError(
                f"{self.path} was written by another version of biped ({exc}); start a new run in another folder"
            ) from None
        for row in rows:
            seq, values, digest = row[0], row[1:-1], row[-1]
            if _digest(values) != digest:
                self._db.close()
                raise BipedError(
                    f"evaluation {seq} of the journal {self.path} was changed after it was written; "
                    "its run cannot be trusted: start a new run in another folder"
                )
            self._cache[values[0]] = self._record(values[2:])

    # --- context manager -------------------------------------------------------
    def __enter__(self) -> "Journal":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        self._db.close()

    # --- meta ------------------------------------------------------------------
    def get_meta(self, key: str) -> Any:
        row = self._db.execute("SELECT value FROM meta WHERE key = ?", (key,)).fetchone()
        return None if row is None else json.loads(row[0])

    def set_meta(self, key: str, value: Any) -> None:
        self._db.execute("INSERT OR REPLACE INTO meta (key, value) VALUES (?, ?)", (key, json.dumps(value)))

    # --- evaluations -----------------------------------------------------------
    @staticmethod
    def _record(row: Sequence[Any]) -> dict[str, Any]:
        """A record from the columns F_l .. wall_s."""
        n = len(_CRITERIA)
        return {"fitness": dict(zip(_CRITERIA, row[:n])), "summary": json.loads(row[n + 4]), "wall_s": row[n + 5]}

    def __len__(self) -> int:
        return len(self._cache)

    def __contains__(self, vector) -> bool:
        return vector_key(vector) in self._cache

    def lookup(self, vector) -> dict[str, Any] | None:
        """The journaled record of ``vector`` (as the objective returned it), or None."""
        return self._cache.get(vector_key(vector))

    def add(self, vector, record: dict[str, Any]) -> None:
        """Journals one evaluation and commits it at once.

        Raises:
          BipedError: if a value is not finite, or the vector has not one entry per name.
        """
        key = vector_key(vector)
        if key in self._cache:
            return
        values = np.asarray(vector, dtype=float).reshape(-1).tolist()
        if len(values) != len(self.names):
            raise BipedError(f"a journal of {len(self.names)} variables got a vector of {len(values)}")
        fit, summary = record["fitness"], record["summary"]
        row = (
            key,
            json.dumps(dict(zip(self.names, values))),
            *(_finite(fit.get(c, 0.0), c) for c in _CRITERIA),
            int(summary["steps"]),
            int(bool(summary["fell"])),
            _finite(summary["distance_m"], "distance_m"),
            _finite(summary["balance_time_s"], "balance_time_s"),
            json.dumps(summary, allow_nan=False),
            _finite(record.get("wall_s", 0.0), "wall_s"),
        )
        self._db.execute(
            f"INSERT INTO evaluations ({', '.join(_COLUMNS)}, created_at, digest) VALUES ({', '.join('?' * (len(_COLUMNS) + 2))})",
            (*row, time.time(), _digest(row)),
        )
        self._cache[key] = {"fitness": dict(fit), "summary": summary, "wall_s": record.get("wall_s", 0.0)}

    def rows(self) -> Iterator[dict[str, Any]]:
        """Every evaluation in journal order, as ``{seq, gains, fitness, summary, wall_s}``."""
        query = f"SELECT seq, gains, {', '.join(_COLUMNS[2:])} FROM evaluations ORDER BY seq"
        for row in self._db.execute(query):
            yield {"seq": row[0], "gains": json.loads(row[1]), **self._record(row[2:])}
