"""Reading run journals from tests without touching them."""

import sqlite3


def journal_rows(path) -> int:
    """How many evaluations the journal at ``path`` holds (0 if it does not exist yet).

    Opened read-only, so polling a journal never creates the file a run is
    about to create.
    """
    if not path.exists():
        return 0
    try:
        with sqlite3.connect(f"file:{path}?mode=ro", uri=True) as db:
            return db.execute("SELECT COUNT(*) FROM evaluations").fetchone()[0]
    except sqlite3.OperationalError:  # created, but its schema not yet written
        return 0
