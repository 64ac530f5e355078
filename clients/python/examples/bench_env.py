"""Env steps per second of `marcopolo.env.parallel_env` over gRPC: every
sensor of a scenario controlled, random actions (each agent's
`action_space.sample()`, seeded), one `step` after the other for a few
seconds. Only `step` is timed: `reset` (creating a game) is not.

    marcopolo serve --addr 127.0.0.1:50051 &
    python3 clients/python/examples/bench_env.py --server 127.0.0.1:50051 \
        --scenario scenarios/figure2.toml --window 32 --interval 1

prints one JSON object (steps/s, mean, p50 and p99 ms per step). Without
--server it starts a local server of its own."""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

import marcopolo.env


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--server", default="local", help="HOST:PORT of marcopolo serve (default: a local server of its own)"
    )
    parser.add_argument("--scenario", default="scenarios/figure2.toml")
    parser.add_argument("--window", type=int, default=32)
    parser.add_argument("--interval", type=float, default=1.0, help="decision interval, s")
    parser.add_argument("--seconds", type=float, default=10.0, help="wall seconds of stepping")
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args()
    if not args.seconds > 0:
        parser.error(f"--seconds: {args.seconds} is not positive")

    env = marcopolo.env.parallel_env(
        args.server, args.scenario, window=args.window, decision_interval=args.interval
    )
    for i, agent in enumerate(env.possible_agents):
        env.action_space(agent).seed(args.seed + i)
    times: list[float] = []
    episode = 0
    try:
        while sum(times) < args.seconds:
            env.reset(seed=args.seed + episode)
            episode += 1
            while env.agents and sum(times) < args.seconds:
                actions = {a: env.action_space(a).sample() for a in env.agents}
                started = time.perf_counter()
                env.step(actions)
                times.append(time.perf_counter() - started)
    finally:
        env.close()
    ms = np.array(times) * 1e3
    print(
        json.dumps(
            {
                "mode": "python-env-grpc",
                "scenario": args.scenario,
                "agents": len(env.possible_agents),
                "window": args.window,
                "interval_s": args.interval,
                "steps": len(times),
                "episodes": episode,
                "steps_per_s": len(times) / sum(times),
                "mean_ms": float(ms.mean()),
                "p50_ms": float(np.percentile(ms, 50)),
                "p99_ms": float(np.percentile(ms, 99)),
            }
        )
    )


if __name__ == "__main__":
    main()
