"""The marcopolo game as reinforcement-learning environments, over gRPC:
`parallel_env` (PettingZoo's `ParallelEnv`, one agent per controlled
sensor) and `single_agent_env` (Gymnasium's `Env`, one sensor, the others
on the paper's policy). Both talk to a `marcopolo serve`: `server=
"HOST:PORT"`, or, left out or "local", the process's local server, which
starts on first use (the binary the wheel carries). They need the `env`
extra (`pip install 'marcopolo-tracking[env]'`), and `render_mode="human"`
the `plot` extra (matplotlib).

`env` is the same game as a PettingZoo AEC env, and `marcopolo.env.
marcopolo_v0` packages all three the way PettingZoo's own environments are
(`env`, `parallel_env`, `raw_env`).

Observations are Dicts: `window` — the (5, W, W) float32 cells around
the sensor (channels free, gain, p_r, others, detections; see the proto's
`ObservationSpace`) —, `position` (x, y) m, `mode` (an index of
`marcopolo.game.MODES`) and `scalars` (time s, P_S^k, area coverage).
With `observation="box"` they are one float32 vector with finite bounds
instead (`marcopolo.env.box`; `to_box` and `to_dict` convert).
Actions are `Discrete(10)` by default — 0 AUTO (the paper's planner
decides), 1 STAY, 2–9 MOVE east, north-east, north, north-west, west,
south-west, south, south-east — or, with `action_type="dict"`, a Dict
adding GOTO to a point (which must be on a free cell of the sensor's kind).
The reward of a sensor for an interval is the proto's `RewardOptions`
formula (detections, k-th detections, captures, minus w_d per metre).
Episodes end by truncation at the scenario's duration; `reset(seed=N)`
plays `marcopolo sim --seed N`'s game (all on AUTO, the very same).

An env pickles and copies as its settings, so vector envs that copy it or
send it to worker processes (SuperSuit's, Gymnasium's, Stable-Baselines3's)
give each copy a game of its own (`marcopolo.env.travel`).

    import marcopolo.env
    env = marcopolo.env.parallel_env(scenario="scenarios/figure2.toml",
                                     window=32, decision_interval=1.0)
    observations, infos = env.reset(seed=1)
    while env.agents:
        actions = {a: env.action_space(a).sample() for a in env.agents}
        observations, rewards, terminations, truncations, infos = env.step(actions)
    env.close()
"""

from __future__ import annotations

from os import PathLike
from typing import Any

try:
    import gymnasium
    import pettingzoo  # noqa: F401
except ImportError as missing:  # pragma: no cover - only without the extra
    raise ImportError(
        f"marcopolo.env needs gymnasium and pettingzoo ({missing.name} is missing): "
        "pip install 'marcopolo-tracking[env]'"
    ) from missing

from . import marcopolo_v0
from .box import box_space, to_box, to_dict
from .parallel import MarcopoloParallelEnv
from .single import MarcopoloEnv

#: `gymnasium.make("marcopolo/Sensor-v0", scenario=..., sensor=...)` (and
#: `server=...`, else the local server) is `single_agent_env(...)` with
#: Gymnasium's wrappers.
gymnasium.register(id="marcopolo/Sensor-v0", entry_point="marcopolo.env.single:MarcopoloEnv")


def parallel_env(
    server: str | None = None, scenario: str | PathLike[str] | None = None, **options: Any
) -> MarcopoloParallelEnv:
    """A PettingZoo `ParallelEnv` of the game on `server` ("HOST:PORT"; None
    or "local": the process's local server):
    `MarcopoloParallelEnv(server, scenario, **options)`, whose docstring
    lists the options (`snapshot`, `settings_toml`, `controlled`, `window`,
    `decision_interval`, `reward`, `full_control`, `action_type`,
    `observation`, `render_mode`, `client_options`)."""
    return MarcopoloParallelEnv(server, scenario, **options)


def env(server: str | None = None, scenario: str | PathLike[str] | None = None, **options: Any) -> Any:
    """The game as a PettingZoo AEC env in PettingZoo's usual wrappers
    (`marcopolo_v0.env`); the arguments are `parallel_env`'s."""
    return marcopolo_v0.env(server, scenario, **options)


def single_agent_env(
    server: str | None = None, scenario: str | PathLike[str] | None = None, **options: Any
) -> MarcopoloEnv:
    """A Gymnasium `Env` controlling one sensor (`sensor=`, default 0), every
    other sensor on AUTO: `MarcopoloEnv(server, scenario, **options)`; the
    options as `parallel_env`'s, `sensor` instead of `controlled`."""
    return MarcopoloEnv(server, scenario, **options)


__all__ = [
    "MarcopoloEnv",
    "MarcopoloParallelEnv",
    "box_space",
    "env",
    "marcopolo_v0",
    "parallel_env",
    "single_agent_env",
    "to_box",
    "to_dict",
]
