"""How many of a learning run's candidates survived each training episode (from its journal).

    python research/push3/survivors.py runs/push3_a runs/push3_b runs/push3_c
"""

import collections
import json
import sqlite3
import sys

for folder in sys.argv[1:]:
    c = sqlite3.connect(f"file:{folder}/journal.sqlite?mode=ro", uri=True)
    survived, n, labels = collections.Counter(), 0, []
    for (summary,) in c.execute("select summary from evaluations order by seq"):
        episodes = json.loads(summary).get("episodes", [])
        labels = labels or [e["label"] for e in episodes]
        n += 1
        survived.update(e["label"] for e in episodes if not e["fell"])
    print(json.dumps({"run": folder, "candidates": n, "survived": {k: survived[k] for k in labels}}))
