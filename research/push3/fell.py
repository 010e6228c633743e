"""The episodes that fell for a learning run's start (its first evaluation) and its best so far.

    python research/push3/fell.py runs/push3_a
"""

import json
import sqlite3
import sys

c = sqlite3.connect(f"file:{sys.argv[1]}/journal.sqlite?mode=ro", uri=True)
rows = c.execute("select seq, F_t, summary from evaluations order by seq").fetchall()
for tag, (seq, f_t, summary) in (("start", rows[0]), ("best", max(rows, key=lambda r: r[1]))):
    fell = [e["label"] for e in json.loads(summary).get("episodes", []) if e["fell"]]
    print(json.dumps({"which": tag, "seq": seq, "F_t": f_t, "fell": len(fell), "labels": fell}))
