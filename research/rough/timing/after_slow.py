"""What follows a slowed step on rough ground: the steps after it in walks that recover and in those that fall.

    python research/rough/diagnose.py --set push_off_end=toe-off --set swing_foot_pitch=-0.05 \
        --out /tmp/d.json --steps /tmp/steps.json
    python research/rough/timing/after_slow.py /tmp/steps.json

Reads diagnose.py's every-step records (--steps).  A step at risk (after the warm-up, ending in an
exchange) is *slowed* if it lasts more than diagnose.SLOW_STEP; it *leads to a fall* if the walk falls
within the 3 steps after it.  Prints (JSON) the medians of each group's slowed step and of the step
after it, and, per fall, how its last steps look.
"""

from __future__ import annotations

import json
import statistics
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from diagnose import BENT_KNEE, SLOW_STEP  # noqa: E402

WARMUP = 5
HORIZON = 3  # steps: a fall this soon after a slowed step is one it led to


def features(s: dict) -> dict:
    td = s["touchdown"] or {}
    return {
        "duration_s": s["duration_s"],
        "length_m": s["step_length_m"],
        "speed_mps": s["speed_mps"],
        "ready_s": s["ready_s"],
        "early_touchdown": td.get("support_mode") in ("BALANCE", "LANDING"),
        "knee_rad": td.get("knee_rad"),
        "bent_knee": (td.get("knee_rad") or 0.0) > BENT_KNEE,
    }


def medians(rows: list[dict]) -> dict:
    out = {"n": len(rows)}
    for key in rows[0] if rows else ():
        values = [r[key] for r in rows if r[key] is not None]
        if not values:
            continue
        if isinstance(values[0], bool):
            out[key + "_fraction"] = round(sum(values) / len(values), 3)
        else:
            out[key] = round(statistics.median(values), 3)
            out[key + "_range"] = [round(min(values), 3), round(max(values), 3)]
    return out


def main(path: str) -> int:
    with open(path) as f:
        result = json.load(f)
    groups = {"fall": ([], []), "recover": ([], [])}
    for walk in result["walks"]:
        recs = walk["step_records"]
        n = len(recs)
        for i, s in enumerate(recs):
            if s["step"] <= WARMUP + 1 or s["ended"] != "exchange" or s["duration_s"] <= SLOW_STEP or i + 1 >= n:
                continue
            falls = walk["fell"] and n - 1 - i <= HORIZON
            slowed, after = groups["fall" if falls else "recover"]
            slowed.append(features(s))
            after.append(features(recs[i + 1]))
    out = {name: {"slowed": medians(a), "next": medians(b)} for name, (a, b) in groups.items()}
    print(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1]))
