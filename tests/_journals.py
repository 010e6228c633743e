"""Reading run journals from tests without touching them."""

import signal
import sqlite3
import subprocess
import sys
import time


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


def learn_killed_after(args, run_dir, rows: int, *, within: float) -> int:
    """Runs ``python -m biped`` with ``args`` and ``--out run_dir``, kills it with SIGKILL once its
    journal holds ``rows`` evaluations (or after ``within`` s, or when it ends by itself), and
    returns how many evaluations the journal holds then."""
    proc = subprocess.Popen([sys.executable, "-m", "biped", *map(str, args), "--out", str(run_dir)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)  # fmt: skip
    deadline = time.time() + within
    while journal_rows(run_dir / "journal.sqlite") < rows and time.time() < deadline and proc.poll() is None:
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    return journal_rows(run_dir / "journal.sqlite")
