"""A gain file from the best evaluation in a run's journal, for a run stopped before it wrote best.json.

    python research/bisect/journal_best.py runs/bisect-p3 research/bisect/p2_best.json research/bisect/p3_best.json

The gains are the journal's best (highest F_t); the robot, controller and initial tables are the start file's
(the runs of research/bisect learn the 13 gains alone, so the start's settings are the run's).
"""

from __future__ import annotations

import json
import sqlite3
import sys

run, start, out = sys.argv[1:4]
db = sqlite3.connect(f"{run}/journal.sqlite")
seq, gains, fitness, total = db.execute("select seq, gains, fitness, F_t from evaluations order by F_t desc, seq limit 1").fetchone()
count = db.execute("select count(*) from evaluations").fetchone()[0]
base = json.load(open(start))
doc = {"gains": json.loads(gains), **{k: base[k] for k in ("robot", "controller", "initial") if k in base},
       "fitness": json.loads(fitness),
       "provenance": [f"evaluation {seq} of {count} in {run}/journal.sqlite (the best F_t, {total:.4f}; the run was stopped "
                      f"at its time budget), the settings of {start}"]}
with open(out, "w") as f:
    json.dump(doc, f, indent=2)
print(out, seq, count, total)
