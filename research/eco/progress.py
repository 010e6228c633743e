"""A learning run's progress from its journal (read-only): the best F_t so far and the cheapest nominal walks.

Usage: python research/eco/progress.py runs/DIR [MIN_SPEED]

Prints one JSON object: evaluations, wall time, the start's and the best's training F_t, F_b and nominal
walk (cost of transport, speed), and the five cheapest nominal walks at MIN_SPEED m/s or more (default 0.65)
whose training F_b is no worse than the start's minus 0.01 (the nominal walk is the journal summary's).
"""

import json
import sqlite3
import sys


def walk(row):
    seq, f_t, fitness, summary = row
    fit, s = json.loads(fitness), json.loads(summary)
    return {"seq": seq, "F_t": round(f_t, 4), "F_b": round(fit["F_b"], 4), "cot": round(s["cost_of_transport"] or 9, 4),
            "speed": round(s["mean_speed_mps"], 4), "out_of_range": s.get("joints_out_of_range")}


con = sqlite3.connect(f"file:{sys.argv[1]}/journal.sqlite?mode=ro", uri=True)
min_speed = float(sys.argv[2]) if len(sys.argv) > 2 else 0.65
rows = list(con.execute("select seq, F_t, fitness, summary from evaluations order by seq"))
times = [t for (t,) in con.execute("select created_at from evaluations order by seq")]
start, best = walk(rows[0]), walk(max(rows, key=lambda r: r[1]))
ok = [w for w in map(walk, rows) if w["speed"] >= min_speed and w["F_b"] >= start["F_b"] - 0.01]
print(json.dumps({"evaluations": len(rows), "wall_s": round(times[-1] - times[0], 1), "start": start, "best": best,
                  "cheapest": sorted(ok, key=lambda w: w["cot"])[:5]}, indent=1))
