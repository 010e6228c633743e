"""A learning run's progress from its journal: evaluations, the best F_t so far, wall time per evaluation.

    python research/push3/progress.py runs/push3_a
"""

import json
import sqlite3
import sys

folder = sys.argv[1]
c = sqlite3.connect(f"file:{folder}/journal.sqlite?mode=ro", uri=True)
rows = c.execute("select seq, F_t, wall_s, created_at, summary from evaluations order by seq").fetchall()
best = max(rows, key=lambda r: r[1])
first = rows[0]
falls = [sum(e["fell"] for e in json.loads(r[4]).get("episodes", [])) for r in (first, best)]
print(json.dumps({"evaluations": len(rows), "first_F_t": first[1], "best_F_t": best[1], "best_seq": best[0],
                  "episodes_fell_first_best": falls, "episodes": len(json.loads(first[4]).get("episodes", [])),
                  "elapsed_s": round(rows[-1][3] - rows[0][3], 1), "mean_wall_s": round(sum(r[2] for r in rows) / len(rows), 2)}))
