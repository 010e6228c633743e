"""Cost of transport against commanded speed: the `cruise` gain set walked at each speed.

For every commanded speed of ``--speeds`` (default 0.40 to 0.90 m/s by 0.05), a
``--duration`` s walk of ``--gains`` (default cruise) with ``[controller]
speed`` set, and over its settled part (from ``--settle`` s on, when the launch
and the command's ramp are over) the measured speed (the torso's progress over
that time), the cost of transport of eq. (9) over m g d (the motors' |tau
dtheta|, negative work counted as a cost too) and of the positive work only
(what a motor that recovers its negative work would pay), the mean |torso
pitch|, and the walk's joints out of range.  Prints JSON ``{"gains", "duration_s",
"settle_s", "rows": [...], "minimum": {...}}``; with ``--plot PATH`` also draws
both curves.  The tutorial "walk at the speed you ask for" renders the table
(``--json-out docs/results/cost_vs_speed.json``) and shows the plot.

Usage:
  nice -n 10 python benchmarks/cost_vs_speed.py [--speeds 0.4,0.5,...] [--plot docs/images/cruise_cost_of_transport.png]
      [--json-out docs/results/cost_vs_speed.json]
"""

from __future__ import annotations

import argparse
import dataclasses

import numpy as np

from biped.control.gains import load_gain_set
from biped.experiments.config import ExperimentConfig
from biped.sim.simulate import simulate
from biped.sim.trajectory import QPOS_NAMES

from _results import add_json_out, emit  # benchmarks/_results.py: --json-out for the docs

MOTORS = [QPOS_NAMES.index(f"{joint}_{side}") for side in ("right", "left") for joint in ("hip", "ankle")]  # ctrl order


def settled_costs(traj, settle: float, mass: float, gravity: float) -> dict:
    """Speed and costs of transport of ``traj`` from ``settle`` s to its end."""
    i = int(np.searchsorted(traj.time, settle))
    time, x = traj.time[i:], traj.torso_com[i:, 0]
    power = traj.torque[i:-1] * np.diff(traj.qpos[i:, MOTORS], axis=0)  # J per tick and motor, tau dtheta
    distance = float(x[-1] - x[0])
    return {
        "measured_mps": distance / float(time[-1] - time[0]),
        "cot_eq9": float(np.abs(power).sum()) / (mass * gravity * distance),
        "cot_positive": float(power[power > 0].sum()) / (mass * gravity * distance),
        "mean_abs_pitch_rad": float(np.abs(traj.torso_pitch[i:]).mean()),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--gains", default="cruise", help="a gain set with a speed schedule (default cruise)")
    parser.add_argument("--speeds", default=",".join(f"{v:.2f}" for v in np.arange(0.40, 0.901, 0.05)))
    parser.add_argument("--duration", type=float, default=30.0, help="s of each walk (default 30)")
    parser.add_argument("--settle", type=float, default=10.0, help="s after the start before it counts (default 10)")
    parser.add_argument("--plot", metavar="PATH", help="also draw cost of transport against speed into this image")
    add_json_out(parser)
    args = parser.parse_args()
    gain_set = load_gain_set(args.gains)
    sim = ExperimentConfig.load(None, base=gain_set.settings).sim
    rows = []
    for speed in (float(v) for v in args.speeds.split(",")):
        controller = dataclasses.replace(sim.controller, speed=speed)
        traj = simulate(gain_set.gains, duration=args.duration, spec=sim.robot, controller=controller,
                        initial=sim.initial)  # fmt: skip
        s = traj.summary
        row = {"command_mps": speed, "fell": s["fell"], "balance_time_s": s["balance_time_s"],
               "joints_out_of_range": s["joints_out_of_range"]}  # fmt: skip
        if traj.time[-1] > args.settle + 1.0:
            row |= settled_costs(traj, args.settle, sim.robot.total_mass, sim.robot.gravity)
        rows.append(row)
    walked = [r for r in rows if not r["fell"] and "cot_eq9" in r]
    result = {"gains": args.gains, "duration_s": args.duration, "settle_s": args.settle, "rows": rows,
              "minimum": {key: min(walked, key=lambda r: r[key])["command_mps"] if walked else None
                          for key in ("cot_eq9", "cot_positive")}}  # fmt: skip
    if args.plot:
        plot(walked, args.plot, args.gains)
    emit(result, args.json_out)


def plot(rows: list[dict], path: str, gains: str) -> None:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(5.0, 3.2), layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    v = [r["measured_mps"] for r in rows]
    ax.plot(v, [r["cot_eq9"] for r in rows], "o-", label="eq. (9): |tau dtheta|")
    ax.plot(v, [r["cot_positive"] for r in rows], "s--", label="positive work only")
    ax.set_xlabel("measured speed (m/s)")
    ax.set_ylabel("cost of transport (-)")
    ax.set_title(f"{gains}: cost of transport against commanded speed", fontsize=10, loc="left")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.savefig(path, dpi=150)


if __name__ == "__main__":
    main()
