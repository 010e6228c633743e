"""How fast the Gymnasium environments step (needs ``pip install 'biped[gym]'``).

Prints JSON with, all measured in this one run on this machine:

* ``torque_steps_per_s``: steps per second of ``biped/PassiveBiped-v0``
  made with ``gymnasium.make`` (its default wrappers included), over whole
  5.5 s episodes (reset included): the actions replay the torques that the
  paper's controller gave with the ``walker`` gains, which reproduces that
  walk exactly, so no episode ends early;
* ``torque_unwrapped_steps_per_s``: the same on ``env.unwrapped``;
* ``open_loop_steps_per_s``: MuJoCo alone replaying the same torques
  (``mj_step`` for each 3 ms tick, no environment): the floor;
* ``controller_in_python_steps_per_s``: the env driven by the paper's
  controller run as plain Python on its observations (what
  ``tests/test_envs_torque.py`` does);
* ``returns``: the undiscounted return (and its terms) of one episode of
  ``biped/PassiveBiped-v0`` without reset noise, for the paper's controller
  with the ``walker`` and ``p0`` gains, zero torques and uniform random
  torques (``action_space.seed(0)``): the reward's scale;
* ``bandit_s_per_step_walker``: seconds per step of
  ``biped/PassiveBipedGains-v0`` with the ``walker`` gains (a whole 5.5 s
  walk, the longest a step can take at the default settings);
* ``bandit_s_per_step_random``: the mean over ``--samples`` uniform random
  actions (their walks mostly end in an early fall).

Medians over ``--repeats`` rounds, every variant timed once per round.

Usage: python benchmarks/envs.py [--repeats N] [--samples N]
"""

from __future__ import annotations

import argparse
import platform
import statistics
import time

import gymnasium
import mujoco
import numpy as np

import biped.envs
from biped.control import tick as T
from biped.control.controller import Controller
from biped.control.fsm import FsmState, Phase
from biped.control.gains import load_gains
from biped.sim.simulate import simulate

from _results import add_json_out, emit  # benchmarks/_results.py: --json-out for the docs


def _episode(env, torques: np.ndarray) -> int:
    env.reset(seed=0)
    for k, action in enumerate(torques, 1):
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            return k
    return len(torques)


def _open_loop(env, torques: np.ndarray) -> int:
    env.reset(seed=0)  # the initial condition, then MuJoCo alone
    model, data, substeps = env.model, env.data, env.substeps
    for action in torques:
        data.ctrl[:] = action
        mujoco.mj_step(model, data, substeps)
    return len(torques)


def _paper_controller(env, gains):
    """A policy: the paper's controller with ``gains``, on the env's observations."""
    sim = env.sim
    controller = Controller(gains, config=sim.controller, spec=sim.robot)
    controller.reset(FsmState(support=sim.initial.support, phase=Phase.BALANCE))
    memory, params = np.array(controller.memory), np.array(controller.params)
    return lambda obs: np.array(T.control_tick(obs, memory, params))


def _controlled(env, gains) -> int:
    return _returns(env, _paper_controller(env, gains))["steps"]


def _returns(env, policy) -> dict[str, object]:
    """One episode of ``policy`` (reset with seed 0): return, its terms, steps, the end."""
    obs, _ = env.reset(seed=0)
    out = {"return": 0.0, "reward_forward": 0.0, "reward_survive": 0.0, "reward_ctrl": 0.0, "steps": 0}
    while True:
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        out["return"] += reward
        for term in ("reward_forward", "reward_survive", "reward_ctrl"):
            out[term] += info[term]
        out["steps"] += 1
        if terminated or truncated:
            out["end"] = info["fall_reason"] or "truncated"
            out["time_s"] = info["time"]
            return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=10)
    parser.add_argument("--samples", type=int, default=16)
    add_json_out(parser)
    args = parser.parse_args()

    gains = load_gains("walker")
    traj = simulate(gains)
    assert not traj.summary["fell"], "the benchmark needs a gait that walks the whole episode"
    torques = traj.torque.copy()
    made = gymnasium.make(biped.envs.TORQUE_ID, reset_noise_scale=0.0)
    raw = biped.envs.PassiveBipedEnv(reset_noise_scale=0.0)
    assert _episode(raw, torques) == raw.max_episode_steps  # the replay walks the whole episode

    variants = {
        "torque_steps_per_s": lambda: _episode(made, torques),
        "torque_unwrapped_steps_per_s": lambda: _episode(raw, torques),
        "open_loop_steps_per_s": lambda: _open_loop(raw, torques),
        "controller_in_python_steps_per_s": lambda: _controlled(raw, gains),
    }
    rates: dict[str, list[float]] = {name: [] for name in variants}
    for fn in variants.values():
        fn()  # warm-up
    for _ in range(args.repeats):
        for name, fn in variants.items():
            t = time.perf_counter()
            steps = fn()
            rates[name].append(steps / (time.perf_counter() - t))
    results: dict[str, object] = {name: statistics.median(v) for name, v in rates.items()}
    results["env_overhead_us_per_step"] = 1e6 * (
        1 / results["torque_steps_per_s"] - 1 / results["open_loop_steps_per_s"]
    )

    raw.action_space.seed(0)
    policies = {
        "walker": _paper_controller(raw, gains),
        "p0": _paper_controller(raw, load_gains("p0")),
        "zero torques": lambda obs: np.zeros(4),
        "random torques": lambda obs: raw.action_space.sample(),
    }
    results["returns"] = {name: _returns(raw, policy) for name, policy in policies.items()}

    bandit = gymnasium.make(biped.envs.GAINS_ID)
    bandit.reset(seed=0)
    bandit.step(gains.to_vector())  # warm-up
    walker_s = []
    for _ in range(args.repeats):
        t = time.perf_counter()
        bandit.reset()
        bandit.step(gains.to_vector())
        walker_s.append(time.perf_counter() - t)
    bandit.action_space.seed(0)
    random_s, fell = [], 0
    for _ in range(args.samples):
        action = bandit.action_space.sample()
        t = time.perf_counter()
        bandit.reset()
        info = bandit.step(action)[4]
        random_s.append(time.perf_counter() - t)
        fell += bool(info["summary"]["fell"])
    results["bandit_s_per_step_walker"] = statistics.median(walker_s)
    results["bandit_s_per_step_random"] = statistics.mean(random_s)
    results["bandit_random_fell"] = f"{fell}/{args.samples}"
    results["episode_steps"] = raw.max_episode_steps
    results["repeats"] = args.repeats
    results["machine"] = (
        f"{platform.machine()}, {platform.python_implementation()} {platform.python_version()}, "
        f"mujoco {mujoco.__version__}, gymnasium {gymnasium.__version__}"
    )
    emit(results, args.json_out, default=float)


if __name__ == "__main__":
    main()
