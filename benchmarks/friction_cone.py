"""MuJoCo's friction cone against the friction coefficient: what a walk measures of friction, and what of the cone.

A walk that never slips should not care how far above its need the friction coefficient is.
With MuJoCo's pyramidal cone (its default, and ``[robot] friction_cone``'s) the cone's edges mix
the contact's normal and tangential directions, so the coefficient also sets how soft the
contact is (MuJoCo issue 1649); the elliptic cone keeps the two apart.  For every gain set of
``--gains``, every cone and every coefficient of ``--frictions``, prints JSON with the walk of
``--duration`` s (``biped walk --gains NAME --config C.toml --duration D --json``, C.toml holding
``[robot] friction = F`` and ``friction_cone = CONE``): whether it fell and when (s), the
distance (m), the steps and the cost of transport (eq. 9 over m g d), keyed
``result[gain set][cone][friction]``.

Usage: python benchmarks/friction_cone.py [--gains robust] [--frictions 0.5,0.8,...] [--duration 20] [--json-out PATH]
"""

from __future__ import annotations

import argparse
import dataclasses

from biped.control.gains import load_gains
from biped.robot.spec import FRICTION_CONES
from biped.sim.config import SimConfig
from biped.sim.simulate import simulate

from _results import add_json_out, emit  # benchmarks/_results.py: --json-out


def walk(name: str, friction: float, cone: str, duration: float) -> dict:
    """The walk of gain set ``name`` on ground of ``friction`` under ``cone``."""
    gains = load_gains(name)
    sim = SimConfig.for_gains(gains)  # the gain set's own robot, controller and start
    robot = dataclasses.replace(sim.robot, friction=friction, friction_cone=cone)
    s = simulate(gains, duration=duration, spec=robot, controller=sim.controller, initial=sim.initial).summary
    return {"fell": s["fell"], "balance_time_s": s["balance_time_s"], "distance_m": s["distance_m"], "steps": s["steps"],
            "cost_of_transport": s["cost_of_transport"]}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--gains", default="robust", help="comma-separated gain sets (default robust)")
    parser.add_argument("--frictions", default="0.5,0.8,1.2,2,3,4,5,10,20", help="friction coefficients")
    parser.add_argument("--duration", type=float, default=20.0, help="s of every walk (default 20)")
    add_json_out(parser)
    args = parser.parse_args()
    frictions = [float(f) for f in args.frictions.split(",")]
    result = {name: {cone: {f"{f:g}": walk(name, f, cone, args.duration) for f in frictions} for cone in FRICTION_CONES}
              for name in args.gains.split(",")}  # fmt: skip
    emit(result, args.json_out)


if __name__ == "__main__":
    main()
