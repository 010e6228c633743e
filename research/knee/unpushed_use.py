"""How often the knee hold acts in robust-floor-start's unpushed walk, and how hard.

For each SETTING (``key=value[,key=value...]`` of ``[controller]`` keys on top of the gain set's table, as
research/ankle/sweep.py takes them; it should turn ``knee_hold`` on), a 20 s unpushed walk with the setting on;
every control tick (from FROM s on) with a leg in LANDING (the FSM's LOADING) is replayed through the measurement,
and one JSON line gives the support ticks, those where the support knee is bent past ``knee_hold_threshold`` (the
hold acts), the largest support-knee flexion there (rad) and hold torque (N m), and whether the walk's torques
equal those of the walk with ``knee_hold = "off"`` (bit for bit).

    python research/knee/unpushed_use.py knee_hold=loading,knee_hold_gain=20
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "ankle"))
from replay import main, support_ticks, walk_pair  # noqa: E402  (research/ankle/replay.py)

from biped.control.fsm import LegMode  # noqa: E402
from biped.control.layout import LEG  # noqa: E402


def measure(setting: str, duration: float, start: float) -> dict:
    pair = walk_pair(setting, "knee_hold", duration)
    loading, acts, worst_knee = 0, 0, 0.0
    for _, meas, sup in support_ticks(pair.traj, pair.spec, start, (LegMode.LANDING,)):
        knee = float(meas[sup + LEG.at.knee])
        loading += 1
        if knee > pair.config.knee_hold_threshold:
            acts += 1
            worst_knee = max(worst_knee, knee)
    return {"setting": setting, "from_s": start, "duration_s": duration, "loading_ticks": loading,
            "hold_acts_ticks": acts, "largest_knee_rad": round(worst_knee, 4),
            "largest_hold_Nm": round(max(pair.config.knee_hold_gain, 0.0) * worst_knee, 3),
            "fell": pair.traj.summary["fell"], "same_torques_as_off": pair.same_torques()}


if __name__ == "__main__":
    main(measure, __doc__)
