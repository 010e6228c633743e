"""At the backward-push stall, which foot could act: each foot's heel and toe loads, its centre of pressure, its mode.

robust-floor-start (its own controller table, CONTROLLER on top: a Python dict literal of ``[controller]`` keys), pushed
IMPULSE N s at PHASE of the step from exchange 5 (the referee's push time).  Every 30 ms from 0.05 s before the push to
1.0 s after it prints, per leg: its LegMode (SWING, PUSH_OFF, LANDING = support in LOADING with a passive ankle,
BALANCE, RELEASED), lean and lean rate, heel and toe loads (N), the centre of pressure ahead of the ankle (m; the heel's
contact point is at -heel_lever, the toe's at +toe_lever), and the ankle torque; then, for the support leg in LOADING,
the most dorsiflexion (leg pushed forward) its motor could add while the foot stays flat (the "load" bound:
cop_margin x load x heel_lever + the spring and damper's torque, biped.control.tick.tipping_bounds).  A summary line
per case: the support leg's lean and rate while LOADING lasts, the trailing foot's load then, the time LOADING lasts.

    python research/ankle/stall_feet.py "{}" --phase 0.125 --impulse -3.5
    python research/ankle/stall_feet.py "{}" --summary   # the four cases -3.5 / -4 N s at phases 0 and 1/8
"""

from __future__ import annotations

import argparse
import ast
import json

import mujoco
import numpy as np

from biped.control.config import ControllerConfig
from biped.control.fsm import LegMode
from biped.control.gains import load_gain_set
from biped.control.tick import tipping_bounds
from biped.robot.mjcf import build_model
from biped.robot.physics import Physics
from biped.robot.spec import RobotSpec
from biped.sim.axes import step_at
from biped.sim.simulate import simulate

CASES = [(0.0, -3.5), (0.0, -4.0), (0.125, -3.5), (0.125, -4.0)]


def run(controller: dict, phase: float, impulse: float, verbose: bool) -> dict:
    gain_set = load_gain_set("robust-floor-start")
    config = ControllerConfig(**{**dict(gain_set.settings["controller"]), **controller})
    spec = RobotSpec(**gain_set.settings.get("robot", {}))
    at = step_at(simulate(gain_set.gains, duration=8.0, controller=config, spec=spec), 5)
    if at is None:
        raise SystemExit(f"the unpushed walk with {controller} takes no 6 steps in 8 s (it falls): no push time")
    t_k, period, _, _ = at
    push = t_k + phase * period
    traj = simulate(gain_set.gains, duration=8.0, controller=config, spec=spec, push=(push, impulse))
    model = build_model(spec)
    data = mujoco.MjData(model)
    physics = Physics(model, data, spec)
    heel, toe = spec.heel_lever, spec.toe_lever
    if verbose:
        print(f"push {impulse:+g} N s at {push:.3f} s (phase {phase:g}); fell={traj.summary['fell']} "
              f"({traj.summary['fall_reason']})")
        print("time  | leg: mode lean rate heel toe CoP ankle_Nm | ... | support-in-LOADING dorsi room N m")
    loading = []  # (time, support lean, rate, support load, trailing load, dorsi room, cop)
    for i in range(len(traj.time)):
        t = traj.time[i]
        if not push - 0.05 <= t <= push + 1.0:
            continue
        data.qpos[:], data.qvel[:] = traj.qpos[i], traj.qvel[i]
        data.sensordata[:] = traj.contact_force[i]
        m = physics.measure()
        cols, room = [], None
        for side, leg, ankle_col in (("R", m.right, 1), ("L", m.left, 3)):
            mode = LegMode(int(traj.leg_mode[i, 0 if side == "R" else 1]))
            load = leg.heel_force + leg.toe_force
            cop = (toe * leg.toe_force - heel * leg.heel_force) / load if load > 1.0 else float("nan")
            cols.append(f"{side} {mode.name[:8]:8s} {leg.leg:+.3f} {leg.leg_rate:+.2f} {leg.heel_force:4.0f} "
                        f"{leg.toe_force:4.0f} {cop:+.3f} {traj.torque[i, ankle_col]:+6.2f}")
            if mode == LegMode.LANDING:
                other = m.left if side == "R" else m.right
                dorsi, _ = tipping_bounds(load, leg.ankle, leg.ankle_rate, 5.5, 11.5, 0.8, toe, heel,
                                          spec.ankle_stiffness, spec.ankle_damping)
                room = dorsi
                loading.append((t, leg.leg, leg.leg_rate, load, other.heel_force + other.toe_force, dorsi, cop,
                                leg.heel_force > 1.0 and leg.toe_force > 1.0))
        if verbose and i % 10 == 0:
            print(f"{t:.3f} | " + " | ".join(cols) + (f" | {room:.2f}" if room is not None else ""))
    a = np.array([row[:7] for row in loading]) if loading else np.zeros((0, 7))
    after = a[a[:, 0] > push] if len(a) else a
    flat = [row[7] for row in loading if row[0] > push]
    out = {"phase": phase, "impulse_Ns": impulse, "push_s": round(push, 3), "fell": traj.summary["fell"],
           "loading_after_push_s": round(float(len(after) * (traj.time[1] - traj.time[0])), 3)}
    if len(after):
        out.update({
            "support_lean_rad": [round(float(after[:, 1].min()), 3), round(float(after[:, 1].max()), 3)],
            "support_rate_radps": [round(float(after[:, 2].min()), 2), round(float(after[:, 2].max()), 2)],
            "support_load_N_median": round(float(np.median(after[:, 3])), 1),
            "trailing_load_N": {"median": round(float(np.median(after[:, 4])), 1),
                                "zero_from_s": next((round(float(r[0]), 3) for r in after if r[4] < 1.0), None)},
            "support_flat_fraction": round(float(np.mean(flat)), 3),
            "support_cop_m_median": round(float(np.nanmedian(after[:, 6])), 4),
            "dorsi_room_Nm_median": round(float(np.median(after[:, 5])), 2),
        })  # fmt: skip
    return out


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("controller", help="a dict literal of [controller] keys on top of the gain set's")
    parser.add_argument("--phase", type=float, default=0.125)
    parser.add_argument("--impulse", type=float, default=-3.5, help="N s, + forward")
    parser.add_argument("--summary", action="store_true", help="one JSON line for each of the four stall cases")
    args = parser.parse_args(argv)
    controller = ast.literal_eval(args.controller)
    if args.summary:
        for phase, impulse in CASES:
            print(json.dumps(run(controller, phase, impulse, verbose=False)))
    else:
        print(json.dumps(run(controller, args.phase, args.impulse, verbose=True)))


if __name__ == "__main__":
    main()
