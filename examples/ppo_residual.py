"""PPO (Stable-Baselines3) on ``biped/PassiveBipedResidual-v0``: a learning curve against the controller alone.

The residual env starts every policy from a walking gait (here the ``robust-v1``
gain set's controller, the ``robust`` the shipped curve was measured on before issue
17 re-shipped it; the env's default is today's ``robust``) and lets PPO add bounded
torques on top.  This script
trains PPO for a short budget and evaluates, every ``--eval-every`` steps,
the deterministic policy on the same seeded episodes as the controller alone
(a zero residual), then prints the curve as JSON and, with ``--json-out``,
writes it with its provenance for the docs (``docs/results/ppo_residual.json``)::

    pip install -e ".[gym,rl]"          # stable-baselines3 and a CPU torch
    python examples/ppo_residual.py --timesteps 40000 --json-out docs/results/ppo_residual.json

Training takes minutes, so CI does not run it; ``tests/test_examples.py`` runs it
for 128 steps where Stable-Baselines3 is installed, to keep it working.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import shlex
import sys
import time
from pathlib import Path

import numpy as np

ENV_KWARGS = {"normalize_action": True, "dtype": "float32", "residual_fraction": 0.25}


def make_env(seed: int | None = None, **kwargs):
    """The residual env as PPO sees it: a [-1, 1] action and float32 spaces."""
    import gymnasium

    import biped.envs

    return gymnasium.make(biped.envs.RESIDUAL_ID, **{**ENV_KWARGS, **kwargs})


def evaluate(policy, env, seeds: list[int]) -> dict:
    """Mean return, distance (m) and time walked (s) over one episode per seed.

    Args:
      policy: observation -> action, or None for the controller alone (a zero residual).
      env: the env to evaluate on.
      seeds: the reset seeds.
    """
    returns, distances, times, falls = [], [], [], 0
    for seed in seeds:
        obs, info = env.reset(seed=seed)
        start, total = info["x_position"], 0.0
        while True:
            action = np.zeros(env.action_space.shape, env.action_space.dtype) if policy is None else policy(obs)
            obs, reward, terminated, truncated, info = env.step(action)
            total += reward
            if terminated or truncated:
                break
        returns.append(total)
        distances.append(info["x_position"] - start)
        times.append(info["time"])
        falls += int(terminated)
    return {
        "return_mean": round(float(np.mean(returns)), 2),
        "return_std": round(float(np.std(returns)), 2),
        "distance_m": round(float(np.mean(distances)), 3),
        "time_s": round(float(np.mean(times)), 3),
        "falls": falls,
        "episodes": len(seeds),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--timesteps", type=int, default=40_000, help="PPO training steps (default 40000)")
    parser.add_argument("--eval-every", type=int, default=8_000, help="evaluate the policy every this many steps")
    parser.add_argument("--eval-episodes", type=int, default=3, help="seeded episodes per evaluation")
    parser.add_argument("--duration", type=float, default=5.5, help="s of each episode (default 5.5, the paper's)")
    parser.add_argument("--n-steps", type=int, default=2048, help="PPO's rollout length per update (default 2048)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json-out", type=Path, metavar="PATH", help="also write the JSON with its provenance here")
    args = parser.parse_args(argv)
    try:
        from stable_baselines3 import PPO
        from stable_baselines3.common.callbacks import BaseCallback
    except ImportError:
        print("examples/ppo_residual.py needs Stable-Baselines3: pip install -e '.[gym,rl]'", file=sys.stderr)
        return 2
    import torch

    torch.set_num_threads(1)  # a small MLP: threads only contend with the physics
    started = time.perf_counter()
    env = make_env(max_episode_duration=args.duration)
    eval_env = make_env(max_episode_duration=args.duration)
    seeds = [1000 + i for i in range(args.eval_episodes)]
    baseline = evaluate(None, eval_env, seeds)
    print(f"controller alone: {baseline}", file=sys.stderr)

    model = PPO(
        "MlpPolicy", env, seed=args.seed, device="cpu", verbose=0,
        n_steps=args.n_steps, batch_size=min(128, args.n_steps), learning_rate=3e-4, gamma=0.99,
        policy_kwargs={"net_arch": [64, 64], "log_std_init": -1.0},  # explore gently around the walking gait
    )

    def policy(obs):
        return model.predict(obs, deterministic=True)[0]

    curve = [{"timesteps": 0, **evaluate(policy, eval_env, seeds)}]
    print(f"PPO at 0 steps: {curve[-1]}", file=sys.stderr)

    class Evaluate(BaseCallback):
        def _on_step(self) -> bool:
            if self.num_timesteps % args.eval_every == 0:
                curve.append({"timesteps": int(self.num_timesteps), **evaluate(policy, eval_env, seeds)})
                print(f"PPO at {self.num_timesteps} steps: {curve[-1]}", file=sys.stderr)
            return True

    model.learn(total_timesteps=args.timesteps, callback=Evaluate())
    if curve[-1]["timesteps"] != model.num_timesteps:
        curve.append({"timesteps": int(model.num_timesteps), **evaluate(policy, eval_env, seeds)})
    result = {
        "env": "biped/PassiveBipedResidual-v0",
        "env_kwargs": {**ENV_KWARGS, "max_episode_duration": args.duration, "gains": "robust-v1"},
        "algorithm": f"PPO (stable-baselines3 defaults but n_steps {args.n_steps}, batch {min(128, args.n_steps)}, net [64, 64], log_std_init -1)",
        "seed": args.seed,
        "eval_seeds": seeds,
        "controller_alone": baseline,
        "ppo": curve,
        "wall_s": round(time.perf_counter() - started, 1),
    }
    print(json.dumps(result, indent=2))
    if args.json_out is not None:
        from biped.experiments.learn import biped_version

        argv_out = [a for a in (argv if argv is not None else sys.argv[1:])]
        if "--json-out" in argv_out:
            i = argv_out.index("--json-out")
            del argv_out[i : i + 2]
        record = {
            "command": shlex.join(["python", "examples/ppo_residual.py", *argv_out]),
            "measured": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
            "biped_version": biped_version(),
            "cpus": os.cpu_count(),
            "load_average": [round(v, 1) for v in os.getloadavg()],
            "result": result,
        }
        args.json_out.parent.mkdir(parents=True, exist_ok=True)
        args.json_out.write_text(json.dumps(record, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
