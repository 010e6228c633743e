"""The run journal: every evaluation of a run, in an SQLite database.

Each evaluation is committed in its own transaction as soon as it is known,
so a run killed at any moment (Ctrl-C, ``kill -9``, a power cut of the
process) keeps every evaluation it finished.  Resuming replays the
optimiser from the start with the journal as a cache: the optimisers are
deterministic, so the replay asks for the same points in the same order, gets
the journaled values back without simulating, and carries on from the first
point the journal does not hold.  Nothing is repeated and nothing is lost.

Trust.  Every row is checked whenever it is read: its ``digest`` (a changed
value), then its contents (JSON objects where objects belong, finite
numbers, a summary with the fields a verdict reads), each JSON text through
:func:`biped.inputs.parse_json` (bounded nesting and digits).  A row that
fails is one :class:`~biped.errors.BipedError` line, never half-used.  A
journal opened for writing (a run, a resume) is also checked whole when it is
opened, row by row without holding them (SQLite's ``quick_check`` and every
row): what a resume replays is trusted before the optimiser starts.  A
reader that shows a few rows (``biped report``) opens it with
``verify=False``: it checks what it reads, so a report of a million-row
journal reads a few rows, not a million.  Lookups are indexed queries, so
memory does not grow with the journal.

Criteria by name.  A row's fitness is a JSON object of criterion name ->
value (the names of :class:`biped.criteria.Fitness`), so a new criterion is
no schema change; ``F_t`` is also a column, to order rows by it.  A journal
of schema 1 (one SQL column per criterion) is migrated when it is opened
for writing, in one transaction, its digests checked first; opened for
reading it is migrated in memory, the file untouched.

A full disk (SQLite's "database or disk is full", or any other write error)
is one line naming the journal: every evaluation committed before it is
kept, and ``biped learn --resume`` continues once there is room.

A journal opened for writing is left in rollback (``DELETE``) mode when it
is closed, so a finished run leaves no ``-wal`` or ``-shm`` file beside it.

Schema 2 (one database per run folder, ``journal.sqlite``)::

    meta(key TEXT PRIMARY KEY, value TEXT)          -- the run's identity, as JSON; 'schema' = 2
    evaluations(
        seq INTEGER PRIMARY KEY AUTOINCREMENT,      -- evaluation order
        key BLOB UNIQUE,                            -- the variables vector's float64 bytes
        gains TEXT,                                 -- the variables by name, JSON
        fitness TEXT,                               -- criterion name -> value, JSON
        F_t REAL,                                   -- fitness["F_t"], to order by
        summary TEXT,                               -- the walk summary, JSON
        wall_s REAL,                                -- seconds the evaluation took
        created_at REAL,                            -- Unix time it was journaled
        digest TEXT)                                -- SHA-256 of key .. wall_s, checked on every read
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
from biped.inputs import parse_json
from biped.optimize.base import point_key

JOURNAL_NAME = "journal.sqlite"
#: The schema this module writes (meta key ``schema``).
SCHEMA_VERSION = 2
#: Schema 1's criteria columns, in their order (read only to migrate).
_CRITERIA_V1 = ("F_l", "F_b", "F_e", "F_c", "F_f", "F_p", "F_v", "F_cot", "F_t")
_COLUMNS_V1 = ("key", "gains", *_CRITERIA_V1, "steps", "fell", "distance_m", "balance_time_s", "summary", "wall_s")

_TABLE = """
CREATE TABLE IF NOT EXISTS {name} (
    seq INTEGER PRIMARY KEY AUTOINCREMENT,
    key BLOB NOT NULL UNIQUE,
    gains TEXT NOT NULL,
    fitness TEXT NOT NULL,
    F_t REAL NOT NULL,
    summary TEXT NOT NULL,
    wall_s REAL NOT NULL,
    created_at REAL NOT NULL,
    digest TEXT NOT NULL
);
"""
_SCHEMA = (
    "CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);"
    + _TABLE.format(name="evaluations")
    + "CREATE INDEX IF NOT EXISTS evaluations_by_F_t ON evaluations (F_t DESC, seq);"
)
#: The columns a row's digest covers, in order.
_COLUMNS = ("key", "gains", "fitness", "F_t", "summary", "wall_s")
_SELECT = f"SELECT seq, {', '.join(_COLUMNS)}, digest FROM evaluations"
#: The summary fields every journaled walk has (what a verdict and the journal's callers read).
_SUMMARY_NUMBERS = ("distance_m", "balance_time_s")

#: The journal key of a variables vector: its float64 bytes, with -0.0 read as 0.0.
vector_key = point_key


def _digest(row: Sequence[Any]) -> str:
    """SHA-256 of a row's columns, each written exactly (floats by repr)."""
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


def _is_number(value: Any) -> bool:
    return not isinstance(value, bool) and isinstance(value, (int, float)) and math.isfinite(value)


def _non_finite(obj: Any, prefix: str = "") -> list[str]:
    """The dotted keys (``energy_audit.remainder_J``) of the NaNs and infinities in a JSON-like value."""
    if isinstance(obj, float):
        return [] if math.isfinite(obj) else [prefix or "a value"]
    items = obj.items() if isinstance(obj, dict) else enumerate(obj) if isinstance(obj, (list, tuple)) else ()
    return [bad for key, value in items for bad in _non_finite(value, f"{prefix}.{key}" if prefix else str(key))]


def _all_finite(obj: Any, depth: int = 0) -> bool:
    """True if every number in a parsed JSON value is finite (nesting bounded by parse_json)."""
    if isinstance(obj, float):
        return math.isfinite(obj)
    if isinstance(obj, dict):
        return all(_all_finite(v, depth + 1) for v in obj.values())
    if isinstance(obj, list):
        return all(_all_finite(v, depth + 1) for v in obj)
    return True


def _write_error(path: Path, exc: BaseException) -> BipedError:
    """One line for a write the disk refused; the journal keeps what it committed before."""
    reason = " ".join(str(getattr(exc, "strerror", None) or exc).split())
    return BipedError(
        f"cannot write to the journal {path} ({reason}); every evaluation committed before is kept in it: "
        f"free space (or fix the folder), then run biped learn --resume {path.parent}"
    )


class Journal:
    """An SQLite journal of evaluations; a context manager.

    Args:
      path: the database file (created with its folder if missing).
      names: the names of the variables vector's entries (default: the 13 gains).
      readonly: open an existing journal for reading only (nothing is created
        or changed on disk; a schema-1 journal is migrated in memory).
      verify: check the whole journal when opening it (SQLite's
        ``quick_check`` and every row); rows are checked as they are read
        either way.  Default: True.

    Raises:
      BipedError: if the file is not a journal, was written by another version
        of biped, is damaged, or holds a row whose values were changed.
    """

    def __init__(self, path: str | Path, *, names: Sequence[str] = NAMES, readonly: bool = False, verify: bool = True):
        self.path = Path(path)
        self.names = tuple(names)
        self.readonly = readonly
        self._count: int | None = None
        try:
            if readonly:
                # as_uri percent-escapes the path, so '#', '?' and '%' in a folder name stay part of it
                uri = self.path.absolute().as_uri() + "?mode=ro"
                self._db = sqlite3.connect(uri, uri=True, isolation_level=None)
            else:
                self.path.parent.mkdir(parents=True, exist_ok=True)
                self._db = sqlite3.connect(self.path, isolation_level=None)
        except sqlite3.Error as exc:
            raise BipedError(f"{self.path} is not a usable journal database ({exc}); remove it or pick another folder") from None
        except OSError as exc:
            raise _write_error(self.path, exc) from None
        try:
            self._prepare(verify)
        except sqlite3.Error as exc:
            self._db.close()
            if _is_full(exc):
                raise _write_error(self.path, exc) from None
            raise BipedError(f"{self.path} is not a usable journal database ({exc}); remove it or pick another folder") from None
        except BaseException:
            self._db.close()
            raise

    def _prepare(self, verify: bool) -> None:
        if not self.readonly:
            self._db.execute("PRAGMA journal_mode=WAL")
            self._db.execute("PRAGMA synchronous=NORMAL")  # durable against a killed process
        if verify:
            check = self._db.execute("PRAGMA quick_check").fetchone()[0]
            if check != "ok":
                raise BipedError(f"the journal {self.path} is damaged ({check}); its run cannot be trusted: "
                                 "start a new run in another folder")  # fmt: skip
        schema = _schema_of(self._db)
        if schema is None and not self.readonly:
            self._db.executescript(_SCHEMA)
            self._db.execute("INSERT OR IGNORE INTO meta (key, value) VALUES ('schema', ?)", (str(SCHEMA_VERSION),))
        elif schema == 1:
            if self.readonly:  # the file stays as it is: migrate a copy in memory
                memory = sqlite3.connect(":memory:", isolation_level=None)
                self._db.backup(memory)
                self._db.close()
                self._db = memory
            _migrate(self._db, self.path)
        elif schema is None:
            raise BipedError(f"{self.path} is not a readable biped journal (no such table: evaluations); "
                             "give a run folder biped learn wrote")  # fmt: skip
        elif schema != SCHEMA_VERSION:
            raise BipedError(f"{self.path} was written by another version of biped (an unknown schema); "
                             "start a new run in another folder")  # fmt: skip
        if verify:
            for row in self._db.execute(_SELECT + " ORDER BY seq"):
                self._checked(row)

    # --- context manager -------------------------------------------------------
    def __enter__(self) -> "Journal":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        """Closes the database; a writer first folds its write-ahead log back in (no ``-wal``/``-shm`` left)."""
        if not self.readonly:
            try:
                self._db.execute("PRAGMA wal_checkpoint(TRUNCATE)")
                self._db.execute("PRAGMA journal_mode=DELETE")  # refused while a reader has it open: fine, it stays WAL
            except sqlite3.Error:
                pass  # a full disk or a reader: the log stays and SQLite replays it on the next open
        self._db.close()

    def _damaged(self, exc: sqlite3.Error) -> BipedError:
        return BipedError(f"the journal {self.path} is damaged ({exc}); its run cannot be trusted: "
                          "start a new run in another folder")  # fmt: skip

    def _read(self, sql: str, params: Sequence[Any] = ()) -> Iterator[tuple]:
        """The rows of a query; a page found damaged while reading (a journal opened unverified) is one line."""
        try:
            yield from self._db.execute(sql, params)
        except sqlite3.Error as exc:
            raise self._damaged(exc) from None

    def _one(self, sql: str, params: Sequence[Any] = ()) -> tuple | None:
        try:
            return self._db.execute(sql, params).fetchone()
        except sqlite3.Error as exc:
            raise self._damaged(exc) from None

    # --- meta ------------------------------------------------------------------
    def get_meta(self, key: str) -> Any:
        """The meta value ``key`` (parsed JSON), or None.

        Raises:
          BipedError: if the stored value is not JSON.
        """
        row = self._one("SELECT value FROM meta WHERE key = ?", (key,))
        if row is None:
            return None
        try:
            return parse_json(row[0] if isinstance(row[0], str) else "", source=f"the {key!r} stored in {self.path}")
        except BipedError as exc:
            raise BipedError(f"{exc}; its run cannot be trusted: start a new run in another folder") from None

    def set_meta(self, key: str, value: Any) -> None:
        """Stores ``value`` (JSON) under ``key``.

        Raises:
          BipedError: if the disk refuses the write.
        """
        try:
            self._db.execute("INSERT OR REPLACE INTO meta (key, value) VALUES (?, ?)", (key, json.dumps(value)))
        except sqlite3.Error as exc:
            raise _write_error(self.path, exc) from None

    # --- evaluations -----------------------------------------------------------
    def _bad(self, seq: Any, what: str) -> BipedError:
        return BipedError(
            f"evaluation {seq} of the journal {self.path} {what}; its run cannot be trusted: start a new run in another folder"
        )

    def _checked(self, row: Sequence[Any]) -> dict[str, Any]:
        """A row ``(seq, key .. wall_s, digest)`` as ``{seq, gains, fitness, summary, wall_s}``, or a BipedError."""
        seq, values, digest = row[0], row[1:-1], row[-1]
        if _digest(values) != digest:
            raise self._bad(seq, "was changed after it was written")
        _, gains, fitness, f_t, summary, wall_s = values
        parsed = []
        for name, text in (("gains", gains), ("fitness", fitness), ("summary", summary)):
            if not isinstance(text, str):
                raise self._bad(seq, f"holds {name} that are not JSON text")
            try:
                value = parse_json(text, source=name)
            except BipedError:
                raise self._bad(seq, f"holds {name} that are not valid JSON") from None
            if not isinstance(value, dict):
                raise self._bad(seq, f"holds {name} that are a JSON {type(value).__name__}, not an object")
            parsed.append(value)
        gains, fitness, summary = parsed
        if not all(_is_number(v) for v in gains.values()) or not all(_is_number(v) for v in fitness.values()):
            raise self._bad(seq, "holds a gain or criterion that is not a finite number")
        if not _is_number(f_t) or fitness.get("F_t") != f_t:
            raise self._bad(seq, f"holds an F_t of {f_t!r} that is not its fitness' finite F_t")
        if not _is_number(wall_s):
            raise self._bad(seq, f"holds a wall time of {wall_s!r}, not a finite number")
        steps = summary.get("steps")
        if (isinstance(steps, bool) or not isinstance(steps, int) or steps < 0 or not isinstance(summary.get("fell"), bool)
                or not all(_is_number(summary.get(k)) for k in _SUMMARY_NUMBERS) or not _all_finite(summary)):  # fmt: skip
            raise self._bad(seq, "holds a summary without whole steps, a fell flag and finite numbers")
        return {"seq": seq, "gains": gains, "fitness": fitness, "summary": summary, "wall_s": wall_s}

    @staticmethod
    def _record(row: dict[str, Any]) -> dict[str, Any]:
        return {"fitness": row["fitness"], "summary": row["summary"], "wall_s": row["wall_s"]}

    def __len__(self) -> int:
        if self._count is None:
            self._count = self._one("SELECT COUNT(*) FROM evaluations")[0]
        return self._count

    def __contains__(self, vector) -> bool:
        return self._has(vector_key(vector))

    def _has(self, key: bytes) -> bool:
        return self._one("SELECT 1 FROM evaluations WHERE key = ?", (key,)) is not None

    def lookup(self, vector) -> dict[str, Any] | None:
        """The journaled record of ``vector`` (as the objective returned it), or None.

        Raises:
          BipedError: if its row fails its checks.
        """
        row = self._one(_SELECT + " WHERE key = ?", (vector_key(vector),))
        return None if row is None else self._record(self._checked(row))

    def add(self, vector, record: dict[str, Any]) -> None:
        """Journals one evaluation and commits it at once.

        Args:
          vector: the variables (one entry per name).
          record: ``{"fitness": {criterion name: value, ... "F_t": ...}, "summary": {...}, "wall_s": s}``.

        Raises:
          BipedError: if a value is not finite, the vector has not one entry
            per name, or the disk refuses the write (the journal keeps every
            evaluation committed before).
        """
        key = vector_key(vector)
        if self._has(key):
            return
        values = np.asarray(vector, dtype=float).reshape(-1).tolist()
        if len(values) != len(self.names):
            raise BipedError(f"a journal of {len(self.names)} variables got a vector of {len(values)}")
        summary = record["summary"]
        fitness = {str(name): _finite(value, name) for name, value in record["fitness"].items()}
        if "F_t" not in fitness:
            raise BipedError("an evaluation's fitness has no F_t; a journal keeps whole fitnesses only (this is a bug in biped)")
        for name in _SUMMARY_NUMBERS:
            _finite(summary[name], name)
        summary = {**summary, "steps": int(summary["steps"]), "fell": bool(summary["fell"])}
        try:
            summary_text = json.dumps(summary, allow_nan=False)
        except ValueError:  # a NaN or an infinity deeper in (its energy audit): one line, as _finite's, not a traceback
            raise BipedError(f"an evaluation's summary holds {', '.join(_non_finite(summary))} that are not finite; "
                             "a journal keeps finite values only (this is a bug in biped)") from None
        row = (
            key,
            json.dumps(dict(zip(self.names, values))),
            json.dumps(fitness, allow_nan=False),
            fitness["F_t"],
            summary_text,
            _finite(record.get("wall_s", 0.0), "wall_s"),
        )
        try:
            self._db.execute(
                f"INSERT INTO evaluations ({', '.join(_COLUMNS)}, created_at, digest) VALUES ({', '.join('?' * (len(_COLUMNS) + 2))})",
                (*row, time.time(), _digest(row)),
            )
        except sqlite3.Error as exc:
            raise _write_error(self.path, exc) from None
        if self._count is not None:
            self._count += 1

    def rows(self) -> Iterator[dict[str, Any]]:
        """Every evaluation in journal order, as ``{seq, gains, fitness, summary, wall_s}``, each checked."""
        for row in self._read(_SELECT + " ORDER BY seq"):
            yield self._checked(row)

    def top(self, n: int) -> list[dict[str, Any]]:
        """The ``n`` evaluations of highest F_t (ties: the earlier first), each checked."""
        limit = min(int(n), 2**63 - 1)  # SQLite's largest integer; any more is every row (biped report --top 1e30)
        return [self._checked(r) for r in list(self._read(_SELECT + " ORDER BY F_t DESC, seq LIMIT ?", (limit,)))]

    def first(self) -> dict[str, Any] | None:
        """The first evaluation (the start), checked, or None for an empty journal."""
        row = self._one(_SELECT + " ORDER BY seq LIMIT 1")
        return None if row is None else self._checked(row)

    def wall_s(self) -> float:
        """s, the summed wall time of every evaluation.

        Raises:
          BipedError: if the sum is not finite (a row holds a crafted wall time).
        """
        total = self._one("SELECT COALESCE(SUM(wall_s), 0) FROM evaluations")[0]
        if not _is_number(total):
            raise BipedError(f"the journal {self.path} sums to a wall time of {total!r}; a row was crafted: "
                             "its run cannot be trusted: start a new run in another folder")  # fmt: skip
        return float(total)


def _is_full(exc: BaseException) -> bool:
    return getattr(exc, "sqlite_errorcode", None) == getattr(sqlite3, "SQLITE_FULL", 13) or "disk is full" in str(exc)


def _schema_of(db: sqlite3.Connection) -> int | None:
    """2 for this module's schema, 1 for one column per criterion, 0 for an unknown table, None for none."""
    columns = {row[1] for row in db.execute("PRAGMA table_info(evaluations)")}
    if not columns:
        return None
    if {"fitness", *_COLUMNS} <= columns:
        return SCHEMA_VERSION
    if set(_COLUMNS_V1) <= columns:
        return 1
    return 0


def _migrate(db: sqlite3.Connection, path: Path) -> None:
    """Schema 1 -> 2 in one transaction: each row's old digest checked, its criteria moved into a JSON object."""
    select = f"SELECT seq, {', '.join(_COLUMNS_V1)}, created_at, digest FROM evaluations ORDER BY seq"
    n = len(_CRITERIA_V1)
    db.execute("BEGIN IMMEDIATE")
    try:
        db.execute(_TABLE.format(name="evaluations_v2").replace("CREATE TABLE IF NOT EXISTS", "CREATE TABLE"))
        insert = f"INSERT INTO evaluations_v2 (seq, {', '.join(_COLUMNS)}, created_at, digest) VALUES ({', '.join('?' * 9)})"
        for row in db.execute(select).fetchall():
            seq, values, created_at, digest = row[0], row[1:-2], row[-2], row[-1]
            if _digest(values) != digest:
                raise BipedError(f"evaluation {seq} of the journal {path} was changed after it was written; "
                                 "its run cannot be trusted: start a new run in another folder")  # fmt: skip
            fitness = dict(zip(_CRITERIA_V1, values[2 : 2 + n]))
            if not all(_is_number(v) for v in fitness.values()):
                raise BipedError(f"evaluation {seq} of the journal {path} holds a criterion that is not a finite number; "
                                 "its run cannot be trusted: start a new run in another folder")  # fmt: skip
            new = (values[0], values[1], json.dumps(fitness), fitness["F_t"], values[-2], values[-1])
            db.execute(insert, (seq, *new, created_at, _digest(new)))
        db.execute("DROP TABLE evaluations")
        db.execute("ALTER TABLE evaluations_v2 RENAME TO evaluations")
        db.execute("CREATE INDEX IF NOT EXISTS evaluations_by_F_t ON evaluations (F_t DESC, seq)")
        db.execute("INSERT OR REPLACE INTO meta (key, value) VALUES ('schema', ?)", (str(SCHEMA_VERSION),))
        db.execute("COMMIT")
    except BaseException:
        if db.in_transaction:
            db.execute("ROLLBACK")
        raise
