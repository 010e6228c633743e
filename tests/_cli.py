"""Runs the real ``biped`` command line in a subprocess, as a user would."""

import os
import subprocess
import sys


def run_cli(*args, cwd=None, timeout=300):
    env = dict(os.environ, MPLBACKEND="Agg", PYTHONUNBUFFERED="1")
    return subprocess.run(
        [sys.executable, "-m", "biped", *map(str, args)],
        capture_output=True,
        text=True,
        cwd=cwd,
        env=env,
        timeout=timeout,
    )


def assert_one_line_error(proc, fragment):
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert fragment in lines[0], lines[0]


#: The warning filters of a fresh interpreter (Python 3.11's defaults), for :func:`run_main`.
_PROCESS_FILTERS = (
    ("default", DeprecationWarning, "__main__"),
    ("ignore", DeprecationWarning, None),
    ("ignore", PendingDeprecationWarning, None),
    ("ignore", ImportWarning, None),
    ("ignore", ResourceWarning, None),
)


def run_main(capfd, *args, cwd=None):
    """Runs ``biped ARGS`` as :func:`run_cli` does, but in this process: :func:`biped.cli.main` with ``capfd``.

    Returns a CompletedProcess (returncode, stdout, stderr) read at the file
    descriptors, so what MuJoCo's C code prints counts as in the real process,
    and every Python warning the command raises is printed on its stderr under
    a fresh interpreter's filters (pytest would otherwise keep it for its
    summary, and a test that wants a quiet stderr would not see it).  An
    exception that the command line would print as a traceback propagates and
    fails the test.  It saves the one to five seconds each process spends
    importing numba, SciPy and MuJoCo; signals, exit codes of the process
    itself and its environment still need :func:`run_cli`.
    """
    import warnings

    from biped import cli

    argv = [str(a) for a in args]
    capfd.readouterr()  # what the test printed before is not the command's
    before = os.getcwd()
    with warnings.catch_warnings(record=True) as caught:
        warnings.resetwarnings()
        for action, category, module in reversed(_PROCESS_FILTERS):
            warnings.filterwarnings(action, category=category, module=module or "")
        try:
            if cwd is not None:
                os.chdir(cwd)
            try:
                code = cli.main(argv)
            except SystemExit as exc:  # argparse: --help (0) or a bad option (2, its lines printed)
                code = 0 if exc.code is None else exc.code if isinstance(exc.code, int) else 1
        finally:
            os.chdir(before)
    out, err = capfd.readouterr()
    err += "".join(warnings.formatwarning(w.message, w.category, w.filename, w.lineno, w.line) for w in caught)
    return subprocess.CompletedProcess(["biped", *argv], code, out, err)
