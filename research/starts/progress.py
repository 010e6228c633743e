"""A learning run's progress from its journal: evaluations so far, the best F_t and its F_b (read-only).

Usage: python research/starts/progress.py runs/DIR
"""

import json
import sqlite3
import sys

con = sqlite3.connect(f"file:{sys.argv[1]}/journal.sqlite?mode=ro", uri=True)
rows = list(con.execute("select seq, F_t, fitness, gains, created_at from evaluations order by seq"))
best = max(rows, key=lambda r: r[1])
fit = json.loads(best[2])
print(json.dumps({"evaluations": len(rows), "first_F_t": rows[0][1], "best_seq": best[0], "best_F_t": best[1],
                  "best_F_b": fit.get("F_b"), "first_F_b": json.loads(rows[0][2]).get("F_b"),
                  "wall_s": round(rows[-1][4] - rows[0][4], 1), "best_gains": json.loads(best[3])}))  # fmt: skip
