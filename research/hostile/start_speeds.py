"""What a start speed far outside the referee's 0.2-1.4 m/s does: the measurement behind MAX_START_SPEED.

Prints one JSON line per gain set and start speed: how the 2 s walk ended and when::

    nice -n 10 .venv/bin/python research/hostile/start_speeds.py   # about 10 s
"""

import json

import biped
from biped.sim.initial import InitialCondition

SPEEDS = (-100, -10, -3, -1, 0, 1.5, 2, 3, 5, 10, 30, 100, 1000, 1e4, 1e6)

if __name__ == "__main__":
    import biped.sim.initial as initial

    initial.MAX_START_SPEED = float("inf")  # measure past the limit the measurement set
    for gains in ("p0", "robust-floor-start"):
        for speed in SPEEDS:
            s = biped.simulate(gains, duration=2, initial=InitialCondition(speed=speed), record="fitness").summary
            print(json.dumps({"gains": gains, "start_speed": speed, "fall_reason": s["fall_reason"],
                              "balance_time_s": round(s["balance_time_s"], 3), "steps": s["steps"]}))
