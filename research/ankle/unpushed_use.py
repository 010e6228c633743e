"""How much the loading ankle acts in an unpushed walk: the share of LOADING ticks with a torque, and its size.

robust-floor-start (its own controller table) with ``[controller] loading_ankle = "stance-rate"`` at each
GAIN@REF given, a 20 s walk: of the control ticks in LOADING from --since s on (3 by default: after the start), the fraction where the new support
ankle's torque is not 0, its mean and least (most negative, N m), and the walk's mean speed.

    python research/ankle/unpushed_use.py 5@1.0 10@1.0 5@0.6 [--since 0]
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from biped.control.config import ControllerConfig
from biped.control.fsm import LegMode
from biped.control.gains import load_gain_set
from biped.robot.spec import RobotSpec
from biped.sim.simulate import simulate



def gain_set_parts(name: str, **controller):
    """A shipped gain set's gains and robot, and its own controller table with ``controller`` on top."""
    gain_set = load_gain_set(name)
    config = ControllerConfig(**{**dict(gain_set.settings["controller"]), **controller})
    return gain_set.gains, config, RobotSpec(**gain_set.settings.get("robot", {}))


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("settings", nargs="+", help="GAIN@REF: N m/(rad/s) @ rad/s")
    parser.add_argument("--since", type=float, default=3.0, help="s: ticks before it (the start) are left out")
    args = parser.parse_args(argv)
    for item in args.settings:
        gain, ref = (float(x) for x in item.split("@"))
        gains, config, spec = gain_set_parts("robust-floor-start", loading_ankle="stance-rate", loading_ankle_gain=gain,
                                             loading_ankle_ref=ref)
        traj = simulate(gains, duration=20.0, controller=config, spec=spec)
        keep = traj.time >= args.since
        landing = traj.leg_mode == int(LegMode.LANDING)
        ankle = np.where(landing[:, 0], traj.torque[:, 1], 0.0) + np.where(landing[:, 1], traj.torque[:, 3], 0.0)
        loading = keep & landing.any(axis=1)
        acting = loading & (ankle != 0.0)
        print(json.dumps({"gain": gain, "ref": ref, "fell": traj.summary["fell"],
                          "loading_ticks": int(loading.sum()), "acting_fraction": round(float(acting.sum() / loading.sum()), 3),
                          "mean_torque_Nm_when_acting": round(float(ankle[acting].mean()), 3) if acting.any() else 0.0,
                          "least_torque_Nm": round(float(ankle[loading].min()), 3),
                          "speed_mps": round(float(traj.summary["mean_speed_mps"]), 4)}))  # fmt: skip


if __name__ == "__main__":
    main()
