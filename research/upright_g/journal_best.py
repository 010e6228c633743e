"""Writes a learning run's best journal row so far as a gain file (gains, robot, controller with the learned variables).

    python research/upright_g/journal_best.py RUN_FOLDER START_GAINS OUT.json [KEY=VALUE ...]

The controller table is the start gain set's with the config's [controller] keys given as KEY=VALUE
(e.g. fast_start=speed) and the journal row's learned constants; for a look at a run in progress
(the run's own best.json is written only at its end).
"""

from __future__ import annotations

import json
import sqlite3
import sys

from biped.control.config import LEARNABLE
from biped.control.gains import load_gain_set


def main() -> None:
    run, start, out, *settings = sys.argv[1:]
    db = sqlite3.connect(f"file:{run}/journal.sqlite?mode=ro", uri=True)
    seq, f_t, gains = db.execute("select seq, F_t, gains from evaluations order by F_t desc, seq limit 1").fetchone()
    values = json.loads(gains)
    base = load_gain_set(start)
    controller = dict(base.settings.get("controller", {}))
    for item in settings:
        key, value = item.split("=", 1)
        try:
            controller[key] = float(value)
        except ValueError:
            controller[key] = value
    controller.update({k: v for k, v in values.items() if k in LEARNABLE})
    data = {"gains": {k: v for k, v in values.items() if k not in LEARNABLE}, "robot": dict(base.settings.get("robot", {})),
            "controller": controller, "note": f"{run} journal row {seq}, F_t {f_t}"}
    with open(out, "w") as f:
        json.dump(data, f, indent=2)
    print(json.dumps({"seq": seq, "F_t": f_t, "out": out}))


if __name__ == "__main__":
    main()
