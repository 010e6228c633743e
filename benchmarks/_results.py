"""``--json-out PATH``: a benchmark's printed JSON, also written to a file the docs render.

Every benchmark prints its result as JSON.  With ``--json-out PATH`` it also writes
``{"command", "measured", "biped_version", "cpus", "load_average", "result"}`` to PATH, where ``result``
is exactly what it printed; the documentation's results pages (``docs/results/*.json``,
rendered by ``docs/_ext/biped_docs.py``) are made this way, so re-measuring a number
means re-running the command, never editing prose.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any, Callable


def interleaved_ms(fns: dict, repeats: int, clock: Callable[[], float] = time.perf_counter) -> dict[str, list[float]]:
    """Times every function once per round, round after round (after one warm-up call each),
    so that load from other processes falls on all of them alike; returns ms per call."""
    for fn in fns.values():
        fn()  # warm-up (and the model cache)
    times: dict[str, list[float]] = {name: [] for name in fns}
    for _ in range(repeats):
        for name, fn in fns.items():
            t = clock()
            fn()
            times[name].append(1e3 * (clock() - t))
    return times


def add_json_out(parser: argparse.ArgumentParser) -> None:
    """Adds ``--json-out PATH`` to a benchmark's parser."""
    parser.add_argument(
        "--json-out", metavar="PATH", type=Path,
        help="also write the JSON with the command, date and biped version to PATH (e.g. docs/results/NAME.json)",
    )


def emit(result: Any, json_out: Path | None, *, indent: int = 2, default=None, command: str | None = None) -> None:
    """Prints ``result`` as JSON and, when ``json_out`` is given, writes it there with its provenance.

    Args:
      result: the benchmark's JSON-ready result.
      json_out: the ``--json-out`` path, or None.
      indent: the printed JSON's indent.
      default: ``json.dumps``'s ``default`` for values JSON does not know (numpy scalars).
      command: the command to record (default: this benchmark's, from ``sys.argv``).
    """
    print(json.dumps(result, indent=indent, default=default))
    if json_out is None:
        return
    from biped.outputs import command_line, results_document, write_text

    record = results_document(result, command=command or command_line(f"benchmarks/{Path(sys.argv[0]).name}",
                                                                      sys.argv[1:], drop="--json-out"))  # fmt: skip
    json_out.parent.mkdir(parents=True, exist_ok=True)
    write_text(json_out, json.dumps(record, indent=2, default=default) + "\n")
