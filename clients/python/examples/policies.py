"""Three sensor policies on the same seeds, through `marcopolo.env`:

- `auto`: every sensor on AUTO, the paper's policy (the very game
  `marcopolo sim --seed N` plays);
- `random`: each sensor draws one of the ten discrete actions (AUTO, STAY,
  MOVE in eight directions) uniformly, every decision;
- `greedy`: each sensor goes to the cell of greatest gain in its window
  (GOTO its centre; it stays where no cell of its window has a positive gain).

All sensors are controlled; a sensor sent to investigate or pursue
follows its task (the env's default, `full_control=False`), so the
policies differ in where idle sensors go. Prints, per policy, the mean
capture rate (captured / entered, per episode) with its 95% Student-t
interval, and each policy's paired difference from `auto` on the same
seeds, and the mean distance a sensor moved.

    python3 clients/python/examples/policies.py --scenario scenarios/figure2.toml --seeds 50

plays on a local server of its own (`--server HOST:PORT` for one of yours).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import numpy as np

import marcopolo.env
from marcopolo.env.spaces import DISCRETE_ACTIONS

Env = marcopolo.env.MarcopoloParallelEnv
Policy = Callable[[Env, dict[str, Any], np.random.Generator], dict[str, Any]]

#: The Dict action's kinds.
AUTO, STAY, MOVE, GOTO = range(4)


def auto(
    env: marcopolo.env.MarcopoloParallelEnv, observations: dict[str, Any], rng: np.random.Generator
) -> dict:
    return {a: {"action": AUTO, "direction": 0, "goal": np.zeros(2, np.float32)} for a in env.agents}


def random(
    env: marcopolo.env.MarcopoloParallelEnv, observations: dict[str, Any], rng: np.random.Generator
) -> dict:
    actions = {}
    for a in env.agents:
        pick = int(rng.integers(DISCRETE_ACTIONS))
        kind = AUTO if pick == 0 else STAY if pick == 1 else MOVE
        actions[a] = {"action": kind, "direction": max(pick - 2, 0), "goal": np.zeros(2, np.float32)}
    return actions


def greedy(
    env: marcopolo.env.MarcopoloParallelEnv, observations: dict[str, Any], rng: np.random.Generator
) -> dict:
    spaces = env.game_spaces
    actions = {}
    for a in env.agents:
        o = observations[a]
        free, gain = o["window"][0], o["window"][1]
        scored = np.where(free > 0, gain, -np.inf)
        row, col = np.unravel_index(int(np.argmax(scored)), scored.shape)
        if not scored[row, col] > 0:
            actions[a] = {"action": STAY, "direction": 0, "goal": np.zeros(2, np.float32)}
            continue
        actions[a] = {
            "action": GOTO,
            "direction": 0,
            "goal": window_cell_centre(spaces, o["position"], row, col),
        }
    return actions


def window_cell_centre(spaces: marcopolo.game.Spaces, position: np.ndarray, row: int, col: int) -> np.ndarray:
    """The centre of window cell (row, col) of a sensor at `position`: the
    window is centred on the sensor's cell, the extra row and column of an
    even W on the low side (the proto's `SensorObservation.window`)."""
    half = spaces.window // 2
    # The sensor's cell in the server's own float32 arithmetic, so a sensor
    # on a cell edge finds the cell the server centred its window on.
    f32 = np.float32
    ix = int(np.floor((f32(position[0]) - f32(spaces.origin[0])) / f32(spaces.cell))) - half + col
    iy = int(np.floor((f32(position[1]) - f32(spaces.origin[1])) / f32(spaces.cell))) - half + row
    return np.array(
        [spaces.origin[0] + (ix + 0.5) * spaces.cell, spaces.origin[1] + (iy + 0.5) * spaces.cell], np.float32
    )


POLICIES: dict[str, Policy] = {"auto": auto, "random": random, "greedy": greedy}


def episode(args: argparse.Namespace, name: str, seed: int) -> dict[str, Any]:
    """One episode of policy `name` on `seed`: its summary."""
    env = marcopolo.env.parallel_env(
        args.server, args.scenario, window=args.window, decision_interval=args.interval, action_type="dict"
    )
    policy, rng = POLICIES[name], np.random.default_rng(seed)
    try:
        observations, _ = env.reset(seed=seed)
        infos: dict[str, Any] = {}
        while env.agents:
            observations, _, _, _, infos = env.step(policy(env, observations, rng))
        return next(iter(infos.values()))["summary"]
    finally:
        env.close()


def capture_rate(summary: dict[str, Any]) -> float:
    entered = summary["targets_entered"]
    return summary["targets_captured"] / entered if entered else math.nan


def t_quantile(p: float, df: int) -> float:
    """Student's t quantile by bisection on its CDF (Simpson's rule on the
    density): no SciPy needed."""

    def cdf(x: float) -> float:
        c = math.exp(math.lgamma((df + 1) / 2) - math.lgamma(df / 2)) / math.sqrt(df * math.pi)
        n = 2000
        h = x / n
        f = [c * (1 + (i * h) ** 2 / df) ** (-(df + 1) / 2) for i in range(n + 1)]
        return 0.5 + h / 3 * (f[0] + f[-1] + 4 * sum(f[1:-1:2]) + 2 * sum(f[2:-1:2]))

    lo, hi = 0.0, 50.0
    for _ in range(60):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if cdf(mid) < p else (lo, mid)
    return (lo + hi) / 2


def interval(values: list[float]) -> tuple[float, float, float]:
    """Mean and its 95% Student-t interval."""
    x = np.array([v for v in values if not math.isnan(v)])
    mean = float(x.mean())
    if len(x) < 2:
        return mean, math.nan, math.nan
    half = t_quantile(0.975, len(x) - 1) * float(x.std(ddof=1)) / math.sqrt(len(x))
    return mean, mean - half, mean + half


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--server", default="local", help="HOST:PORT of marcopolo serve (default: a local server of its own)"
    )
    parser.add_argument("--scenario", default="scenarios/figure2.toml")
    parser.add_argument("--seeds", type=int, default=50, help="seeds 1..N")
    parser.add_argument("--window", type=int, default=11)
    parser.add_argument("--interval", type=float, default=1.0, help="decision interval, s")
    parser.add_argument("--workers", type=int, default=2, help="episodes played at once")
    parser.add_argument("--json", action="store_true", help="one JSON object per policy")
    args = parser.parse_args()
    if args.seeds < 2:
        parser.error(f"--seeds: {args.seeds}; an interval needs at least 2")
    if args.workers < 1:
        parser.error(f"--workers: {args.workers} is not positive")

    seeds = list(range(1, args.seeds + 1))
    rates: dict[str, list[float]] = {}
    distances: dict[str, list[float]] = {}
    with ThreadPoolExecutor(args.workers) as pool:
        for name in POLICIES:
            summaries = list(pool.map(lambda s, n=name: episode(args, n, s), seeds))
            rates[name] = [capture_rate(s) for s in summaries]
            distances[name] = [float(np.mean(s["distance_per_sensor"])) for s in summaries]
            done = sum(not math.isnan(r) for r in rates[name])
            print(f"{name}: {done} episodes", flush=True, file=sys.stderr)

    rows = []
    for name, values in rates.items():
        mean, lo, hi = interval(values)
        diff = interval([v - a for v, a in zip(values, rates["auto"], strict=True)])
        rows.append(
            {
                "policy": name,
                "episodes": len(values),
                "capture_rate": mean,
                "ci95": [lo, hi],
                "minus_auto": diff[0],
                "minus_auto_ci95": [diff[1], diff[2]],
                "distance_m": float(np.mean(distances[name])),
            }
        )
    if args.json:
        for row in rows:
            print(json.dumps(row))
        return
    print(f"{args.scenario}, seeds 1-{args.seeds}, W = {args.window}, interval {args.interval} s")
    print("| policy | capture rate (95% CI) | minus auto, paired (95% CI) | distance per sensor (m) |")
    print("|---|---|---|---|")
    for r in rows:
        lo, hi = r["ci95"]
        d_lo, d_hi = r["minus_auto_ci95"]
        paired = "—" if r["policy"] == "auto" else f"{r['minus_auto']:+.3f} ({d_lo:+.3f} to {d_hi:+.3f})"
        rate = f"{r['capture_rate']:.3f} ({lo:.3f} to {hi:.3f})"
        print(f"| {r['policy']} | {rate} | {paired} | {r['distance_m']:.0f} |")


if __name__ == "__main__":
    main()
