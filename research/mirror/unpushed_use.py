"""How often the mirror step changes robust-floor-start's gait angle in an unpushed walk, and by how much.

For each SETTING (``key=value[,key=value...]`` of ``[controller]`` keys on top of the gain set's table, as
research/ankle/sweep.py takes them), a 20 s unpushed walk with the setting on; every control tick (from FROM s on)
is replayed through biped.control.tick.gait_angle with the mirror step on and off, and one JSON line gives the
ticks where the cap binds, by phase, and the largest reduction of the gait angle (rad), and whether the walk's
torques equal those of the walk without the setting (bit for bit).

    python research/mirror/unpushed_use.py mirror_step=stance-lean,mirror_step_offset=0.25
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "ankle"))
from replay import main, support_ticks, walk_pair  # noqa: E402  (research/ankle/replay.py)

from biped.control import tick as T  # noqa: E402
from biped.control.controller import controller_params  # noqa: E402
from biped.control.fsm import LegMode  # noqa: E402


def measure(setting: str, duration: float, start: float) -> dict:
    pair = walk_pair(setting, "mirror_step", duration)
    p_on = controller_params(pair.gains, pair.config, pair.spec)
    p_off = controller_params(pair.gains, pair.off, pair.spec)
    binds, ticks, worst = {}, 0, 0.0
    for mode, meas, sup in support_ticks(pair.traj, pair.spec, start,
                                         (LegMode.LANDING, LegMode.BALANCE, LegMode.RELEASED)):
        ticks += 1
        cut = T.gait_angle(meas, sup, p_off) - T.gait_angle(meas, sup, p_on)
        if cut > 0.0:
            binds[mode.name] = binds.get(mode.name, 0) + 1
            worst = max(worst, cut)
    return {"setting": setting, "from_s": start, "duration_s": duration, "support_ticks": ticks, "binds": binds,
            "largest_cut_rad": round(worst, 4), "fell": pair.traj.summary["fell"],
            "same_torques_as_off": pair.same_torques()}


if __name__ == "__main__":
    main(measure, __doc__)
