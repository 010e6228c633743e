"""How well the summary's energy audit balances, against a step-by-step replay.

For each named gain set, walks ``--duration`` seconds (the default robot,
the default start), then replays the walk's torques one physics step at a
time (:func:`biped.sim.energy.replay_audit`), which measures the contacts'
and kneecap's work directly.  Prints JSON per gain set:

* ``audit``: the summary's ``energy_audit`` (J);
* ``replay``: the replay's terms (J), ``constraint_J`` the contacts' and
  kneecap's work, ``integrator_J`` the integrator's own dissipation;
* ``closure_J``: motor work + push - damping - (-constraint_J) - change of
  mechanical energy, with the summary's damping and energy change and the
  replay's constraint work: how far the books are from balancing when the
  remainder is measured on its own; ``closure_of_motor_work`` the same as a
  fraction of the motors' positive work;
* ``damping_error``: the summary's (trapezoid, per tick) damping against
  the replay's ``h sum b v'^2``, relative;
* the walk's summary keys (steps, distance, fell, cost of transport).

``tests/test_energy.py`` takes its tolerances from this script's output:

    python benchmarks/energy_audit.py --duration 20
    python benchmarks/energy_audit.py --duration 20 --timestep 0.0005   # the integrator's share halves

Usage: python benchmarks/energy_audit.py [--gains p0,walker,paper,learned] [--duration 20] [--timestep 0.001]
"""

from __future__ import annotations

import argparse
import dataclasses
import time

from biped.robot.spec import RobotSpec
from biped.sim.energy import replay_audit
from biped.sim.simulate import simulate

from _results import add_json_out, emit  # benchmarks/_results.py: --json-out for the docs


def audit_one(name: str, duration: float, spec: RobotSpec) -> dict:
    traj = simulate(name, duration=duration, spec=spec)
    audit = traj.summary["energy_audit"]
    t = time.perf_counter()
    replay = replay_audit(traj, spec=spec)
    motor = audit["motor_positive_J"] + audit["motor_negative_J"]
    closure = motor + audit["push_J"] - audit["damping_J"] + replay["constraint_J"] - audit["mechanical_energy_change_J"]
    s = traj.summary
    return {
        "steps": s["steps"],
        "distance_m": s["distance_m"],
        "fell": s["fell"],
        "balance_time_s": s["balance_time_s"],
        "cost_of_transport": s["cost_of_transport"],
        "energy_J": s["energy_J"],
        "audit": audit,
        "replay": replay,
        "closure_J": closure,
        "closure_of_motor_work": closure / audit["motor_positive_J"],
        "damping_error": audit["damping_J"] / replay["damping_J"] - 1.0,
        "damping_share_of_motor_work": audit["damping_J"] / audit["motor_positive_J"],
        "replay_s": time.perf_counter() - t,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--gains", default="p0,walker,paper,learned")
    parser.add_argument("--duration", type=float, default=20.0)
    parser.add_argument("--timestep", type=float, default=RobotSpec().timestep)
    add_json_out(parser)
    args = parser.parse_args()
    spec = dataclasses.replace(RobotSpec(), timestep=args.timestep)
    out = {"duration_s": args.duration, "timestep_s": args.timestep}
    for name in args.gains.split(","):
        out[name] = audit_one(name, args.duration, spec)
    emit(out, args.json_out)


if __name__ == "__main__":
    main()
