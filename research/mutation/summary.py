#!/usr/bin/env python3
"""Per module: flips tried / of, survived at first, killed on replay (ONLY=), left: from the .jsonl files here."""
import json
import sys
from pathlib import Path

HERE = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).parent / "s11"  # a folder of .jsonl results
for f in sorted(HERE.glob("*.jsonl")):
    if f.name.startswith("replay_"):
        continue
    recs = [json.loads(l) for l in open(f) if l.strip()]
    first = {}
    last = {}
    killed = set()
    pairs = {}  # (before, after) -> the first pass's keys: a replay after an edit above moves the line, not the text
    ids = {}  # (before, after, id) -> the first pass's key, where the same text is at several lines
    for r in recs:
        if not r.get("replay"):
            pairs.setdefault((r["before"], r["after"]), set()).add((r["before"], r["after"], r["line"]))
            ids[(r["before"], r["after"], r["id"])] = (r["before"], r["after"], r["line"])
    for r in recs:
        key = (r["before"], r["after"], r["line"])  # ids shift when the tool gains operators; the text does not
        moved = pairs.get((r["before"], r["after"]), set())
        if r.get("replay") and key not in moved:
            key = next(iter(moved)) if len(moved) == 1 else ids.get((r["before"], r["after"], r["id"]), key)
        if not r.get("replay") and key not in first:
            first[key] = r
        last[key] = r
        if r["status"] == "killed":
            killed.add(key)
    if not first:  # a sample still starting (or one that stopped before its first mutant)
        continue
    tried = len(first)
    of = max(r["of"] for r in first.values())  # the module's count when it was sampled
    survived = [k for k, r in first.items() if r["status"] != "killed"]
    left = [k for k in survived if k not in killed]  # killed by any later replay (new tests, or wider test files)
    extra = [k for k, r in last.items() if k not in first]  # replayed only (earlier sessions' survivors)
    print(f"{f.stem:12s} tried {tried:3d} of {of:3d}  survived {len(survived):2d}  killed by new tests "
          f"{len(survived) - len(left):2d}  left {len(left):2d}" + (f"  (+{len(extra)} replayed from before)" if extra else ""))
    if "-v" in sys.argv:
        for k in left + [k for k in extra if k not in killed]:
            print(f"      left L{last[k]['line']} id {last[k]['id']}: {last[k]['after'][:110]}")
