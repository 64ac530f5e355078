"""Trains a small policy on marcopolo with Stable-Baselines3's PPO through
PettingZoo's training pipeline: the parallel env with the Box observation,
SuperSuit's `pettingzoo_env_to_vec_env_v1` (every controlled sensor an
entry of one vector env, sharing the policy) and `concat_vec_envs_v1` with
worker processes, then a few thousand steps of PPO and the trained
policy's mean reward over one seeded episode against random actions.

Needs `pip install stable-baselines3` (which brings torch) beside
`marcopolo-tracking[train]`:

    python3 clients/python/examples/train_ppo.py --scenario scenarios/figure2.toml --steps 20000

Without --server each process uses its own local server."""

from __future__ import annotations

import argparse
import json
import time

import numpy as np
import supersuit
from stable_baselines3 import PPO
from stable_baselines3.common.utils import set_random_seed

from marcopolo.env import marcopolo_v0


def episode_reward(env, policy, seed: int, steps: int) -> float:
    """Mean reward per agent and step over `steps` steps of episode `seed`:
    `policy(observation)` per agent, or random actions when it is None."""
    rng = np.random.default_rng(seed)
    observations, _ = env.reset(seed=seed)
    total, count = 0.0, 0
    for _ in range(steps):
        actions = {a: int(policy(o) if policy else rng.integers(10)) for a, o in observations.items()}
        observations, rewards, *_ = env.step(actions)
        total += sum(rewards.values())
        count += len(rewards)
        if not env.agents:
            break
    return total / max(count, 1)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--server", default="local", help="HOST:PORT of marcopolo serve (default: local)")
    parser.add_argument("--scenario", default="scenarios/figure2.toml")
    parser.add_argument("--steps", type=int, default=20000, help="PPO's total timesteps (agent steps)")
    parser.add_argument("--copies", type=int, default=2, help="games in the vector env")
    parser.add_argument("--workers", type=int, default=2, help="worker processes (0: none)")
    parser.add_argument("--interval", type=float, default=5.0, help="decision interval, s")
    args = parser.parse_args()

    def make():
        return marcopolo_v0.parallel_env(
            args.server, args.scenario, window=11, decision_interval=args.interval, observation="box"
        )

    vec = supersuit.pettingzoo_env_to_vec_env_v1(make())
    vec = supersuit.concat_vec_envs_v1(
        vec, args.copies, num_cpus=args.workers, base_class="stable_baselines3"
    )
    try:
        started = time.perf_counter()
        # Seeded by hand: PPO(seed=...) calls the vector env's seed(), which
        # SuperSuit's vector envs lack; their games take reset(seed=...), and
        # the episodes PPO's own resets start follow from it.
        set_random_seed(1)
        vec.venv.reset(seed=1)
        model = PPO("MlpPolicy", vec, n_steps=256, batch_size=256, verbose=0)
        model.learn(total_timesteps=args.steps)
        trained_s = time.perf_counter() - started
    finally:
        # Its worker processes wait for orders until closed, even after an error.
        vec.close()

    env = make()
    try:
        trained = episode_reward(env, lambda o: model.predict(o, deterministic=True)[0], 99, 100)
        random = episode_reward(env, None, 99, 100)
    finally:
        env.close()
    print(
        json.dumps(
            {
                "timesteps": model.num_timesteps,
                "train_s": round(trained_s, 1),
                "mean_reward_trained": round(trained, 4),
                "mean_reward_random": round(random, 4),
            }
        )
    )


if __name__ == "__main__":
    main()
