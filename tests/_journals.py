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
        with sqlite3.connect(path.absolute().as_uri() + "?mode=ro", uri=True) as db:  # escaped: '#', '?', '%' in names
            return db.execute("SELECT COUNT(*) FROM evaluations").fetchone()[0]
    except sqlite3.OperationalError:  # created, but its schema not yet written
        return 0


class InterruptAt:
    """A progress hook for run_sweep/run_compare that hits Ctrl-C in run ``index``
    (1-based) once it has made ``nfev`` evaluations; other runs go on untouched."""

    def __init__(self, index: int, nfev: int):
        self.index, self.nfev = index, nfev

    def __call__(self, index, *rest):
        return _Stopper(self.nfev) if index == self.index else _Stopper(None)


class _Stopper:
    def __init__(self, nfev):
        self.nfev = nfev

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False

    def __call__(self, run):
        if self.nfev is not None and run.nfev >= self.nfev:
            raise KeyboardInterrupt
