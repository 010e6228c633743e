"""The support leg's lean rate in LOADING while the new support foot is flat: what loading_brake_ref is set from.

For a gain set with the loading ankle on (``robust``), every tick at which the tick's loading-ankle code runs
(LOADING, support foot flat) is logged by wrapping ``biped.control.laws.loading_ankle``, with the per-tick code
run as plain Python (``BIPED_NO_JIT=1``, set here before biped is imported; the same numbers as compiled, slower).
Prints, unpushed (8 s) and after a push at each given phase of the step from exchange 5 (the referee's push
time), the 5th, 50th and 95th percentiles and the maximum (rad/s) and whether the walk fell.

    python research/brake/rates.py robust --pushes 0:3,0.125:3,0.25:3,0.375:3,0.125:-3 [--config C.toml]
"""

from __future__ import annotations

import argparse
import json
import os

os.environ["BIPED_NO_JIT"] = "1"

import numpy as np  # noqa: E402

from biped.control import laws  # noqa: E402
from biped.sim.axes import step_at  # noqa: E402
from biped.sim.simulate import simulate  # noqa: E402

DURATION = 8.0  # s


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("gains")
    parser.add_argument("--pushes", default="0:3,0.125:3,0.25:3,0.375:3,0.125:-3", help="PHASE:IMPULSE,...")
    args = parser.parse_args()
    log: list[float] = []
    wrapped = laws.loading_ankle

    def spy(rate, gain, ref):
        log.append(rate)
        return wrapped(rate, gain, ref)

    laws.loading_ankle = spy
    t5, period, _, _ = step_at(simulate(args.gains, duration=DURATION), 5)
    cases = [("unpushed", None)] + [
        (item, (t5 + float(item.split(":")[0]) * period, float(item.split(":")[1]))) for item in args.pushes.split(",")
    ]
    for label, push in cases:
        log.clear()
        traj = simulate(args.gains, duration=DURATION, push=push)
        rates = np.array(log)
        row = {"case": label, "fell": bool(traj.summary["fell"]), "ticks": len(rates)}
        if len(rates):
            row.update(zip(("p5", "p50", "p95", "max"), np.round(np.percentile(rates, [5, 50, 95, 100]), 2).tolist()))
        print(json.dumps(row))


if __name__ == "__main__":
    main()
