"""Writes one journal evaluation of a learning run as a gains file that biped walk --gains takes.

Usage: python research/eco/from_journal.py runs/DIR SEQ OUT.json

The gains and learned controller constants of evaluation SEQ over the run's best.json (its robot and
controller tables), so the file walks as that evaluation was scored; its fitness is kept under "fitness".
"""

import json
import sqlite3
import sys

run, seq, out = sys.argv[1], int(sys.argv[2]), sys.argv[3]
con = sqlite3.connect(f"file:{run}/journal.sqlite?mode=ro", uri=True)
gains, fitness = con.execute("select gains, fitness from evaluations where seq = ?", (seq,)).fetchone()
values = json.loads(gains)
best = json.load(open(f"{run}/best.json"))
doc = {"gains": {k: v for k, v in values.items() if k in best["gains"]}, "robot": best["robot"],
       "controller": best["controller"] | {k: v for k, v in values.items() if k not in best["gains"]},
       "fitness": json.loads(fitness), "provenance": [f"{run}/journal.sqlite evaluation {seq}"]}
with open(out, "w") as f:
    json.dump(doc, f, indent=2)
