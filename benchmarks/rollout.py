"""How close one evaluation is to the physics floor.

Prints JSON with, all measured in this one run on this machine:

* ``evaluation_ms``: median wall time of one 5.5 s closed-loop evaluation at
  the default settings (simulation with the controller every 3 ms, recording
  what the fitness needs, plus the fitness), gains ``walker`` (which walks the
  whole 5.5 s, so every evaluation covers the full episode);
* ``full_record_ms``: the same simulation recording every time series;
* ``zero_control_ms``: MuJoCo stepping the same model from the same initial
  state for the same simulated time with zero control (``mj_step`` with
  ``nstep``, no Python in the loop);
* ``open_loop_ms``: MuJoCo stepping the same model through the walker's own
  recorded torques (the same motion and contacts, no controller);
* ``ratio``: evaluation_ms / zero_control_ms, and ``ratio_open_loop``;
* ``audit_ms``: the part of an evaluation that the summary's energy audit
  takes (biped.sim.energy: its passes over the walk's record and its two
  energy evaluations, timed on their own), and ``audit_fraction``, its share
  of ``evaluation_ms``;
* the same with a ``cpu_`` prefix, timed with this process's CPU time,
  which load from other processes on a shared machine disturbs far less.

Usage: python benchmarks/rollout.py [--repeats N]
"""

from __future__ import annotations

import argparse
import platform
import statistics
import time

import mujoco
import numpy as np

from biped.control.gains import load_gains
from biped.evaluate.objective import GaitObjective
from biped.robot.mjcf import build_model
from biped.robot.physics import Physics
from biped.robot.spec import RobotSpec
from biped.sim.energy import JOINTS, energy_audit, mechanical_energy
from biped.sim.initial import InitialCondition, apply_initial_condition
from biped.sim.simulate import simulate

from _results import add_json_out, emit, interleaved_ms  # benchmarks/_results.py: --json-out, timing

DURATION = 5.5  # s


def _initial(model, spec):
    data = mujoco.MjData(model)
    apply_initial_condition(Physics(model, data, spec), InitialCondition(), spec)
    mujoco.mj_forward(model, data)
    return data


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=30)
    add_json_out(parser)
    args = parser.parse_args()

    spec = RobotSpec()
    gains = load_gains("walker")
    objective = GaitObjective()
    record = objective(gains.to_vector())
    assert not record["summary"]["fell"], "the benchmark needs a gait that walks the whole episode"
    model = build_model(spec)
    n_steps = round(DURATION / spec.timestep)
    traj = simulate(gains, duration=DURATION)
    period = round(0.003 / spec.timestep)
    torques = np.repeat(traj.torque, period, axis=0)
    torques = np.vstack([torques, np.repeat(torques[-1:], n_steps, axis=0)])[:n_steps]  # hold the last

    def zero_control():
        data = _initial(model, spec)
        mujoco.mj_step(model, data, n_steps)

    def open_loop():
        data = _initial(model, spec)
        for k in range(0, n_steps, period):
            data.ctrl[:] = torques[k]
            mujoco.mj_step(model, data, period)

    audit_data = _initial(model, spec)
    physics = Physics(model, audit_data, spec)
    legs = [physics.leg_indices(side) for side in ("right", "left")]
    ends = dict(time=traj.time[-1:] + 0.003, qpos=traj.qpos[-1:], qvel=traj.qvel[-1:])

    def audit():  # what biped.sim.simulate does for the summary's energy_audit
        start = mechanical_energy(model, audit_data, forward=False)
        energy_audit(
            time=np.append(traj.time, ends["time"]), qpos=np.vstack([traj.qpos, ends["qpos"]]),
            qvel=np.vstack([traj.qvel, ends["qvel"]]), torque=traj.torque, motors=physics.motor_qpos,
            joints={name: [leg[k] for leg in legs] for k, name in enumerate(JOINTS)},
            damping=model.dof_damping, push_tick=None, push_force=0.0, torso_half_height=0.5 * spec.torso_height,
            energy_start=start, energy_end=mechanical_energy(model, audit_data, forward=True),
        )  # fmt: skip

    fns = {
        "evaluation_ms": lambda: objective(gains.to_vector()),
        "audit_ms": audit,
        "full_record_ms": lambda: simulate(gains, duration=DURATION),
        "zero_control_ms": zero_control,
        "open_loop_ms": open_loop,
    }
    results: dict[str, object] = {}
    # Wall time, and this process's CPU time (which other processes' load
    # on a shared machine disturbs far less).
    for label, clock in (("", time.perf_counter), ("cpu_", time.process_time)):
        times = interleaved_ms(fns, args.repeats, clock)
        for name, values in times.items():
            results[label + name] = statistics.median(values)
        results[label + "ratio"] = results[label + "evaluation_ms"] / results[label + "zero_control_ms"]
        results[label + "ratio_open_loop"] = results[label + "evaluation_ms"] / results[label + "open_loop_ms"]
        results[label + "audit_fraction"] = results[label + "audit_ms"] / results[label + "evaluation_ms"]
    results["simulated_s"] = DURATION
    results["physics_steps"] = n_steps
    results["repeats"] = args.repeats
    results["paper_adams_s"] = 165.0  # the paper: about 30 s of ADAMS time per simulated second
    results["speedup_over_paper"] = 165.0 / (results["evaluation_ms"] / 1e3)
    results["machine"] = f"{platform.machine()}, {platform.python_implementation()} {platform.python_version()}, mujoco {mujoco.__version__}"
    emit({k: round(v, 3) if isinstance(v, float) else v for k, v in results.items()}, args.json_out)


if __name__ == "__main__":
    main()
