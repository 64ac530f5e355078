"""Env steps per second of PettingZoo's training pipeline on marcopolo:
one `parallel_env` stepped alone, then SuperSuit's vector env of `--copies`
games (`pettingzoo_env_to_vec_env_v1` and `concat_vec_envs_v1`) with no
worker process and with `--workers` of them, all with the Box observation
and seeded random actions. A step is one decision interval of one game
(all its agents at once); the vector env's rate counts every copy's.

    python3 clients/python/examples/bench_vector.py --scenario scenarios/figure2.toml

prints one JSON object per setup. Without --server each process uses its
own local server."""

from __future__ import annotations

import argparse
import json
import time

import numpy as np
import supersuit

from marcopolo.env import marcopolo_v0


def rate(step, reset, seconds: float) -> float:
    """Steps per second of `step()` over about `seconds` of wall time."""
    reset()
    steps, started = 0, time.perf_counter()
    while time.perf_counter() - started < seconds:
        step()
        steps += 1
    return steps / (time.perf_counter() - started)


def vector_rate(vec, rng: np.random.Generator, seconds: float) -> float:
    """Steps per second of a vector env under random actions."""
    width = vec.num_envs
    return rate(lambda: vec.step(rng.integers(10, size=width)), lambda: vec.reset(seed=1), seconds)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--server", default="local", help="HOST:PORT of marcopolo serve (default: local)")
    parser.add_argument("--scenario", default="scenarios/figure2.toml")
    parser.add_argument("--window", type=int, default=11)
    parser.add_argument("--copies", type=int, default=2, help="games in the vector env")
    parser.add_argument("--workers", type=int, default=2, help="worker processes of the second vector env")
    parser.add_argument("--seconds", type=float, default=10.0, help="wall seconds per setup")
    args = parser.parse_args()
    if args.copies < 1 or args.workers < 2 or not args.seconds > 0:
        parser.error("--copies must be >= 1, --workers >= 2 and --seconds > 0")

    def make():
        return marcopolo_v0.parallel_env(args.server, args.scenario, window=args.window, observation="box")

    rng = np.random.default_rng(1)
    env = make()
    try:

        def step() -> None:
            env.step({a: int(rng.integers(10)) for a in env.agents})
            if not env.agents:  # the episode is over: a new one, as a vector env would
                env.reset()

        one = rate(step, lambda: env.reset(seed=1), args.seconds)
    finally:
        env.close()
    print(json.dumps({"setup": "one env", "games": 1, "workers": 0, "steps_per_s": round(one, 1)}))
    for workers in (0, args.workers):
        vec = supersuit.pettingzoo_env_to_vec_env_v1(make())
        vec = supersuit.concat_vec_envs_v1(vec, args.copies, num_cpus=workers, base_class="gymnasium")
        try:
            steps = vector_rate(vec, rng, args.seconds)
        finally:
            vec.close()
        games = steps * args.copies
        print(
            json.dumps(
                {
                    "setup": "vector env",
                    "games": args.copies,
                    "workers": workers,
                    "steps_per_s": round(games, 1),
                    "against_one_env": round(games / one, 2),
                }
            )
        )


if __name__ == "__main__":
    main()
