"""Runs a command that prints JSON and writes its result, with its provenance, for the docs.

    python benchmarks/record.py docs/results/sweep.json -- biped sweep --out runs/sweep --json

runs ``biped sweep --out runs/sweep --json`` (``biped`` is this interpreter's ``python -m
biped``), passes its stderr through, and writes ``{"command", "measured", "biped_version",
"cpus", "load_average", "result"}`` to the path, as a benchmark's ``--json-out`` does
(``benchmarks/_results.py``), so the results pages can render studies that are commands.
"""

from __future__ import annotations

import json
import shlex
import subprocess
import sys
from pathlib import Path

from _results import emit


def main() -> int:
    args = sys.argv[1:]
    if len(args) < 3 or args[1] != "--":
        print("usage: python benchmarks/record.py OUT.json -- COMMAND [ARGS...]", file=sys.stderr)
        return 2
    out, command = Path(args[0]), args[2:]
    argv = [sys.executable, "-m", "biped", *command[1:]] if command[0] == "biped" else command
    done = subprocess.run(argv, stdout=subprocess.PIPE, text=True)
    if done.returncode != 0:
        print(f"record.py: {shlex.join(command)} exited with {done.returncode}; nothing written", file=sys.stderr)
        return done.returncode
    sys.argv = [shlex.join(command)]  # the record's command is the study's own, not this wrapper's
    emit(json.loads(done.stdout), out, command=shlex.join(command))
    return 0


if __name__ == "__main__":
    sys.exit(main())
