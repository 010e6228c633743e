"""The run journal: every evaluation of a run, in an SQLite database.

Each evaluation is committed in its own transaction as soon as it is known,
so a run killed at any moment (Ctrl-C, ``kill -9``, a power cut of the
process) keeps every evaluation it finished.  Resuming replays the
optimiser from the start with the journal as a cache: the optimisers are
deterministic, so the replay asks for the same points in the same order, gets
the journaled values back without simulating, and carries on from the first
point the journal does not hold.  Nothing is repeated and nothing is lost.

Schema (one database per run folder, ``journal.sqlite``)::

    meta(key TEXT PRIMARY KEY, value TEXT)          -- the resolved config, as JSON
    evaluations(
        seq INTEGER PRIMARY KEY AUTOINCREMENT,      -- evaluation order
        key BLOB UNIQUE,                            -- the gains vector's float64 bytes
        gains TEXT,                                 -- the 13 gains by name, JSON
        F_l REAL, F_b REAL, F_e REAL, F_c REAL, F_f REAL, F_p REAL, F_t REAL,
        steps INTEGER, fell INTEGER, distance_m REAL, balance_time_s REAL,
        summary TEXT,                               -- the walk summary, JSON
        wall_s REAL,                                -- seconds the evaluation took
        created_at REAL)                            -- Unix time it was journaled
"""

from __future__ import annotations

import json
import sqlite3
import time
from pathlib import Path
from typing import Any, Iterator, Sequence

import numpy as np

from biped.control.gains import NAMES
from biped.errors import BipedError
from biped.optimize.base import point_key

JOURNAL_NAME = "journal.sqlite"
_CRITERIA = ("F_l", "F_b", "F_e", "F_c", "F_f", "F_p", "F_t")

_SCHEMA = """
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS evaluations (
    seq INTEGER PRIMARY KEY AUTOINCREMENT,
    key BLOB NOT NULL UNIQUE,
    gains TEXT NOT NULL,
    F_l REAL NOT NULL, F_b REAL NOT NULL, F_e REAL NOT NULL, F_c REAL NOT NULL,
    F_f REAL NOT NULL, F_p REAL NOT NULL, F_t REAL NOT NULL,
    steps INTEGER NOT NULL, fell INTEGER NOT NULL, distance_m REAL NOT NULL, balance_time_s REAL NOT NULL,
    summary TEXT NOT NULL,
    wall_s REAL NOT NULL,
    created_at REAL NOT NULL
);
"""


#: The journal key of a gains vector: its float64 bytes, with -0.0 read as 0.0.
vector_key = point_key


class Journal:
    """An SQLite journal of evaluations; a context manager.

    Args:
      path: the database file (created with its folder if missing).
    """

    def __init__(self, path: str | Path):
        self.path = Path(path)
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._db = sqlite3.connect(self.path, isolation_level=None)
            self._db.execute("PRAGMA journal_mode=WAL")
            self._db.execute("PRAGMA synchronous=NORMAL")  # durable against a killed process
            self._db.executescript(_SCHEMA)
        except sqlite3.Error as exc:
            raise BipedError(f"{self.path} is not a usable journal database ({exc}); remove it or pick another folder") from None
        self._cache: dict[bytes, dict[str, Any]] = {}
        try:
            rows = self._db.execute(f"SELECT key, {', '.join(_CRITERIA)}, summary, wall_s FROM evaluations").fetchall()
        except sqlite3.Error as exc:  # a journal written by another version of biped
            self._db.close()
            raise BipedError(
                f"{self.path} was written by another version of biped ({exc}); start a new run in another folder"
            ) from None
        for row in rows:
            self._cache[row[0]] = self._record(row[1:])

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
        return {
            "fitness": dict(zip(_CRITERIA, row[: len(_CRITERIA)])),
            "summary": json.loads(row[len(_CRITERIA)]),
            "wall_s": row[len(_CRITERIA) + 1],
        }

    def __len__(self) -> int:
        return len(self._cache)

    def __contains__(self, vector) -> bool:
        return vector_key(vector) in self._cache

    def lookup(self, vector) -> dict[str, Any] | None:
        """The journaled record of ``vector`` (as the objective returned it), or None."""
        return self._cache.get(vector_key(vector))

    def add(self, vector, record: dict[str, Any]) -> None:
        """Journals one evaluation and commits it at once."""
        key = vector_key(vector)
        if key in self._cache:
            return
        fit, summary = record["fitness"], record["summary"]
        gains = dict(zip(NAMES, np.asarray(vector, dtype=float).tolist()))
        self._db.execute(
            f"INSERT INTO evaluations (key, gains, {', '.join(_CRITERIA)}, steps, fell, distance_m,"
            f" balance_time_s, summary, wall_s, created_at) VALUES ({', '.join('?' * (len(_CRITERIA) + 9))})",
            (
                key,
                json.dumps(gains),
                *(float(fit.get(c, 0.0)) for c in _CRITERIA),
                int(summary["steps"]),
                int(bool(summary["fell"])),
                float(summary["distance_m"]),
                float(summary["balance_time_s"]),
                json.dumps(summary),
                float(record.get("wall_s", 0.0)),
                time.time(),
            ),
        )
        self._cache[key] = {"fitness": dict(fit), "summary": summary, "wall_s": record.get("wall_s", 0.0)}

    def rows(self) -> Iterator[dict[str, Any]]:
        """Every evaluation in journal order, as ``{seq, gains, fitness, summary, wall_s}``."""
        query = f"SELECT seq, gains, {', '.join(_CRITERIA)}, summary, wall_s FROM evaluations ORDER BY seq"
        for row in self._db.execute(query):
            yield {"seq": row[0], "gains": json.loads(row[1]), **self._record(row[2:])}
