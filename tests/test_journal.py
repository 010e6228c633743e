"""The run journal (biped/experiments/journal.py): criteria by name, migration, crafted rows, a full disk,
bounded reads, no side files left.  Built by hand, without simulating."""

from __future__ import annotations

import hashlib
import json
import math
import sqlite3

import pytest

from biped.criteria import Fitness
from biped.errors import BipedError
from biped.experiments import journal as journal_module
from biped.experiments.journal import SCHEMA_VERSION, Journal

SUMMARY = {"steps": 3, "fell": True, "distance_m": 0.4, "balance_time_s": 1.25, "fall_reason": "torso"}


def record(k: int, names=Fitness._fields, **extra) -> dict:
    fitness = {name: 0.1 * k + j for j, name in enumerate(names)} | extra
    return {"fitness": fitness, "summary": dict(SUMMARY, steps=k), "wall_s": 0.5}


def vector(k: int) -> list[float]:
    return [float(k)] + [1.0] * 12


def filled(path, n=3) -> None:
    with Journal(path) as journal:
        journal.set_meta("config", {"learn": {"seed": 0}})
        for k in range(n):
            journal.add(vector(k), record(k))


def test_criteria_are_stored_by_name_so_a_new_one_is_no_schema_change(tmp_path):
    path = tmp_path / "journal.sqlite"
    with Journal(path) as journal:
        journal.add(vector(0), record(0, F_upright=0.75))  # a criterion biped does not know (yet)
    with Journal(path) as journal:
        got = journal.lookup(vector(0))
    assert got == record(0, F_upright=0.75)
    assert list(got["fitness"]) == [*Fitness._fields, "F_upright"]
    with sqlite3.connect(path) as db:
        columns = [row[1] for row in db.execute("PRAGMA table_info(evaluations)")]
        stored = json.loads(db.execute("SELECT fitness FROM evaluations").fetchone()[0])
        schema = db.execute("SELECT value FROM meta WHERE key = 'schema'").fetchone()[0]
    assert not set(Fitness._fields) - {"F_t"} & set(columns)  # no column per criterion: F_t only, to order by
    assert stored == record(0, F_upright=0.75)["fitness"] and schema == str(SCHEMA_VERSION)


def _v1_journal(path, rows):
    """A journal as biped wrote it before criteria were stored by name (schema 1)."""
    c = journal_module._CRITERIA_V1
    with sqlite3.connect(path) as db:
        db.execute("CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL)")
        db.execute(f"CREATE TABLE evaluations (seq INTEGER PRIMARY KEY AUTOINCREMENT, key BLOB NOT NULL UNIQUE, "
                   f"gains TEXT NOT NULL, {', '.join(n + ' REAL NOT NULL' for n in c)}, steps INTEGER NOT NULL, "
                   "fell INTEGER NOT NULL, distance_m REAL NOT NULL, balance_time_s REAL NOT NULL, summary TEXT NOT NULL, "
                   "wall_s REAL NOT NULL, created_at REAL NOT NULL, digest TEXT NOT NULL)")  # fmt: skip
        db.execute("INSERT INTO meta VALUES ('config', ?)", (json.dumps({"learn": {"seed": 0}}),))
        for k, rec in rows:
            s = rec["summary"]
            values = (journal_module.vector_key(vector(k)), json.dumps(dict(zip("abcdefghijklm", vector(k)))),
                      *(rec["fitness"][n] for n in c), s["steps"], int(s["fell"]), s["distance_m"], s["balance_time_s"],
                      json.dumps(s), rec["wall_s"])  # fmt: skip
            db.execute(f"INSERT INTO evaluations ({', '.join(journal_module._COLUMNS_V1)}, created_at, digest) "
                       f"VALUES ({', '.join('?' * 19)})", (*values, 1.0, journal_module._digest(values)))  # fmt: skip


def test_an_old_journal_is_migrated_on_open_and_read_in_memory_when_read_only(tmp_path):
    path = tmp_path / "journal.sqlite"
    rows = [(k, record(k, journal_module._CRITERIA_V1)) for k in range(3)]
    _v1_journal(path, rows)
    before = hashlib.sha256(path.read_bytes()).hexdigest()
    with Journal(path, readonly=True) as journal:  # a report: the file stays as it is
        assert [r["fitness"] for r in journal.rows()] == [r["fitness"] for _, r in rows]
    assert hashlib.sha256(path.read_bytes()).hexdigest() == before
    with Journal(path) as journal:  # a resume: migrated in place
        assert len(journal) == 3 and journal.lookup(vector(2)) == rows[2][1]
        assert journal.get_meta("config") == {"learn": {"seed": 0}}
    with Journal(path, readonly=True) as journal:
        assert journal_module._schema_of(journal._db) == SCHEMA_VERSION and journal.top(1)[0]["seq"] == 3


def test_an_old_journal_with_a_changed_row_is_refused_not_migrated(tmp_path):
    path = tmp_path / "journal.sqlite"
    _v1_journal(path, [(k, record(k, journal_module._CRITERIA_V1)) for k in range(3)])
    with sqlite3.connect(path) as db:
        db.execute("UPDATE evaluations SET F_t = 99 WHERE seq = 2")
    with pytest.raises(BipedError, match="evaluation 2 of the journal .* was changed after it was written"):
        Journal(path)
    with sqlite3.connect(path) as db:  # left as it was
        assert "F_l" in [row[1] for row in db.execute("PRAGMA table_info(evaluations)")]


def test_an_unknown_schema_is_one_line(tmp_path):
    path = tmp_path / "journal.sqlite"
    with sqlite3.connect(path) as db:
        db.execute("CREATE TABLE evaluations (seq INTEGER PRIMARY KEY, key BLOB, F_t REAL)")
    for readonly in (False, True):
        with pytest.raises(BipedError, match="written by another version of biped"):
            Journal(path, readonly=readonly)


def _craft(path, column: str, value, seq: int = 2) -> None:
    """Sets one column of row ``seq`` and recomputes its digest, as a careful forger would."""
    with sqlite3.connect(path) as db:
        db.execute(f"UPDATE evaluations SET {column} = ? WHERE seq = ?", (value, seq))
        cols = ", ".join(journal_module._COLUMNS)
        row = db.execute(f"SELECT {cols} FROM evaluations WHERE seq = ?", (seq,)).fetchone()
        db.execute("UPDATE evaluations SET digest = ? WHERE seq = ?", (journal_module._digest(row), seq))


CRAFTED = [
    ("summary", "{not json", "summary that are not valid JSON"),
    ("summary", "[1, 2]", "summary that are a JSON list"),
    ("summary", json.dumps({**SUMMARY, "steps": "3"}), "summary without whole steps"),
    ("summary", json.dumps(SUMMARY).replace("0.4", "NaN"), "summary without whole steps"),
    ("summary", "[" * 5000 + "]" * 5000, "summary that are not valid JSON"),
    ("F_t", math.inf, "F_t of inf"),
    ("F_t", "a string", "F_t of 'a string'"),
    ("F_t", 1e9, "F_t of 1000000000.0 that is not its fitness"),
    ("fitness", json.dumps({"F_t": "high"}), "criterion that is not a finite number"),
    ("fitness", '{"F_t": ' + "9" * 5000 + "}", "criterion that is not a finite number"),
    ("fitness", "3.5", "fitness that are a JSON float"),
    ("gains", "null", "gains that are a JSON NoneType"),
    ("wall_s", "soon", "wall time of 'soon'"),
    ("summary", None, "summary that are not JSON text"),
]


@pytest.mark.parametrize("column, value, fragment", CRAFTED)
def test_a_crafted_row_with_a_recomputed_digest_is_one_line(tmp_path, column, value, fragment):
    path = tmp_path / "journal.sqlite"
    filled(path)
    if value is None:
        with sqlite3.connect(path) as db:  # NOT NULL: a BLOB is what gets past it
            db.execute("UPDATE evaluations SET summary = x'00ff' WHERE seq = 2")
        _craft(path, "wall_s", 0.5)
    else:
        _craft(path, column, value)
    with pytest.raises(BipedError, match="evaluation 2 of the journal") as info:
        Journal(path)  # a resume checks every row when it opens the journal
    assert fragment in str(info.value) and "\n" not in str(info.value)
    with Journal(path, readonly=True, verify=False) as journal:  # a reader checks what it reads
        assert journal.first()["seq"] == 1
        with pytest.raises(BipedError, match=fragment.replace("(", r"\(")):
            list(journal.rows())


def test_stored_settings_that_are_not_json_are_one_line(tmp_path):
    path = tmp_path / "journal.sqlite"
    filled(path)
    with sqlite3.connect(path) as db:
        db.execute("UPDATE meta SET value = '{broken' WHERE key = 'config'")
    with Journal(path, readonly=True) as journal, pytest.raises(BipedError, match="'config' stored in .* is not valid JSON"):
        journal.get_meta("config")


class _FullDisk:
    """A connection whose INSERTs fail as SQLite's do on a full disk."""

    def __init__(self, db):
        self.db = db

    def execute(self, sql, *args):
        if sql.startswith("INSERT"):
            raise sqlite3.OperationalError("database or disk is full")
        return self.db.execute(sql, *args)

    def close(self):
        self.db.close()


def test_a_full_disk_is_one_line_that_keeps_every_evaluation(tmp_path):
    path = tmp_path / "run" / "journal.sqlite"
    filled(path, n=2)
    journal = Journal(path)
    journal._db = _FullDisk(journal._db)
    with pytest.raises(BipedError) as info:
        journal.add(vector(5), record(5))
    message = str(info.value)
    assert "database or disk is full" in message and f"biped learn --resume {path.parent}" in message
    assert "every evaluation committed before is kept" in message
    with pytest.raises(BipedError, match="free space"):
        journal.set_meta("x", 1)
    journal.close()
    with Journal(path) as journal:  # space freed: the journal is whole, and takes the evaluation
        assert len(journal) == 2
        journal.add(vector(5), record(5))
        assert len(journal) == 3


def test_a_closed_journal_leaves_no_side_files(tmp_path):
    path = tmp_path / "journal.sqlite"
    filled(path)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["journal.sqlite"]
    reader = Journal(path, readonly=True)  # a report reading while the run writes
    writer = Journal(path)
    writer.add(vector(9), record(9))
    writer.close()  # the reader keeps WAL mode alive: nothing lost, side files may stay
    assert len(reader) == 4
    reader.close()
    with Journal(path) as journal:
        assert len(journal) == 4
    assert sorted(p.name for p in tmp_path.iterdir()) == ["journal.sqlite"]


def test_a_read_only_uri_is_escaped_for_any_folder_name(tmp_path):
    for name in ("r#1", "q?x", "p%41", "sp ace"):
        path = tmp_path / name / "journal.sqlite"
        filled(path, n=2)
        with Journal(path, readonly=True) as journal:
            assert len(journal) == 2 and journal.get_meta("config") == {"learn": {"seed": 0}}
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["r#1", "q?x", "p%41", "sp ace"])  # no stray 'r' or 'q'


def test_a_reader_reads_only_the_rows_it_shows(tmp_path, monkeypatch):
    """A report of a large journal checks its top rows and its first, not every row (bounded time and memory)."""
    from biped.report.read import read_journal

    path = tmp_path / "journal.sqlite"
    with Journal(path) as journal:
        journal._db.execute("BEGIN")
        for k in range(3000):
            journal.add(vector(k), record(k))
        journal._db.execute("COMMIT")
    checked = []
    original = Journal._checked
    monkeypatch.setattr(Journal, "_checked", lambda self, row: checked.append(row[0]) or original(self, row))
    count, wall, top, first, stored = read_journal(path, top=5)
    assert count == 3000 and wall == pytest.approx(1500.0) and stored is None
    assert [e.seq for e in top] == [3000, 2999, 2998, 2997, 2996] and first.seq == 1
    assert sorted(checked) == [1, 2996, 2997, 2998, 2999, 3000]


def test_a_number_that_is_not_finite_deep_in_a_summary_is_refused_in_one_line(tmp_path):
    """add checks the two summary numbers it stores by name, then writes the summary as strict JSON: a NaN or an
    infinity deeper in (an energy audit's) is a BipedError naming it, as _finite's are, and nothing is written
    (a NaN written would make every later reader refuse the row)."""
    path = tmp_path / "journal.sqlite"
    audit = {"motor_positive_J": 1.0, "remainder_J": math.nan}
    bad = {"fitness": record(0)["fitness"], "summary": dict(SUMMARY, energy_audit=audit, speed=[0.5, math.inf]), "wall_s": 0.5}
    with Journal(path) as journal:
        with pytest.raises(BipedError, match=r"^an evaluation's summary holds energy_audit\.remainder_J, speed\.1 that "
                                             r"are not finite; a journal keeps finite values only \(this is a bug in biped\)$"):
            journal.add(vector(0), bad)
        assert len(journal) == 0 and vector(0) not in journal


def test_top_takes_any_count_of_rows(tmp_path):
    """biped report --top 1e30: any count past SQLite's largest integer is every row, best first."""
    path = tmp_path / "journal.sqlite"
    filled(path)
    with Journal(path, readonly=True) as journal:
        assert [r["seq"] for r in journal.top(10**30)] == [3, 2, 1] and [r["seq"] for r in journal.top(2**63)] == [3, 2, 1]
        assert [r["seq"] for r in journal.top(1)] == [3]


def test_a_full_disk_while_opening_is_the_free_space_line(tmp_path, monkeypatch):
    """A disk that fills while the journal is prepared (its write-ahead log switched on) is told as a full disk,
    with the resume command, not as a database that is not a journal."""
    path = tmp_path / "run" / "journal.sqlite"
    filled(path, n=1)

    def full(self, verify):
        raise sqlite3.OperationalError("database or disk is full")

    monkeypatch.setattr(Journal, "_prepare", full)
    with pytest.raises(BipedError, match=r"cannot write to the journal .*\(database or disk is full\); every evaluation "
                                         r"committed before is kept in it: free space .*biped learn --resume "):
        Journal(path)
