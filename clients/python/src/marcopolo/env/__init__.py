"""The marcopolo game as reinforcement-learning environments, over gRPC:
`parallel_env` (PettingZoo's `ParallelEnv`, one agent per controlled
sensor) and `single_agent_env` (Gymnasium's `Env`, one sensor, the others
on the paper's policy). Both need a running `marcopolo serve` and the
`env` extra (`pip install './clients/python[env]'`).

Observations are Dicts: `window` — the (5, W, W) float32 cells around
the sensor (channels free, gain, p_r, others, detections; see the proto's
`ObservationSpace`) —, `position` (x, y) m, `mode` (an index of
`marcopolo.game.MODES`) and `scalars` (time s, P_S^k, area coverage).
Actions are `Discrete(10)` by default — 0 AUTO (the paper's planner
decides), 1 STAY, 2–9 MOVE east, north-east, north, north-west, west,
south-west, south, south-east — or, with `action_type="dict"`, a Dict
adding GOTO to a point (which must be on a free cell of the sensor's kind).
The reward of a sensor for an interval is the proto's `RewardOptions`
formula (detections, k-th detections, captures, minus w_d per metre).
Episodes end by truncation at the scenario's duration; `reset(seed=N)`
plays `marcopolo sim --seed N`'s game (all on AUTO, the very same).

    import marcopolo.env
    env = marcopolo.env.parallel_env(server="127.0.0.1:50051",
                                     scenario="scenarios/figure2.toml",
                                     window=32, decision_interval=1.0)
    observations, infos = env.reset(seed=1)
    while env.agents:
        actions = {a: env.action_space(a).sample() for a in env.agents}
        observations, rewards, terminations, truncations, infos = env.step(actions)
    env.close()
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from os import PathLike
from typing import Any

try:
    import gymnasium  # noqa: F401
    import pettingzoo  # noqa: F401
except ImportError as missing:  # pragma: no cover - only without the extra
    raise ImportError(
        f"marcopolo.env needs gymnasium and pettingzoo ({missing.name} is missing): "
        "pip install './clients/python[env]'"
    ) from missing

from ..world import World
from .parallel import MarcopoloParallelEnv
from .single import MarcopoloEnv


def parallel_env(
    server: str,
    scenario: str | PathLike[str] | None = None,
    *,
    snapshot: World | None = None,
    settings_toml: str = "",
    controlled: Sequence[int] | None = None,
    window: int | None = None,
    decision_interval: float | None = None,
    reward: Mapping[str, float | bool] | None = None,
    full_control: bool = False,
    action_type: str = "discrete",
    render_mode: str | None = None,
    client_options: Mapping[str, Any] | None = None,
) -> MarcopoloParallelEnv:
    """A PettingZoo `ParallelEnv` of the game on `server` ("HOST:PORT").

    Args:
        scenario: a scenario file (TOML), read once here; or
        snapshot: a `marcopolo.World`, with `settings_toml` its game
            sections (`[targets]`, `[game]`, `[noise]`, `[sensing]`).
        controlled: the sensor ids that are agents (`"sensor_<id>"`); None
            for every sensor. The others play AUTO.
        window: W, the observation window's side in cells (unset: 11).
        decision_interval: seconds of game per `step`, a whole multiple of
            the scenario's dt (unset: dt).
        reward: `RewardOptions` fields (`detection`, `kth`, `capture`,
            `w_d`, `team_reward`).
        full_control: an action overrides a deployed sensor's task too.
        action_type: "discrete" (default) or "dict" (adds GOTO).
        render_mode: None or "rgb_array" (`render()` returns the picture).
        client_options: `marcopolo.Client` keywords (`ca_file`, `token`, …).

    Raises:
        ServiceError: the server refused the game (the field it names).
    """
    return MarcopoloParallelEnv(
        server,
        scenario,
        snapshot=snapshot,
        settings_toml=settings_toml,
        controlled=controlled,
        window=window,
        decision_interval=decision_interval,
        reward=reward,
        full_control=full_control,
        action_type=action_type,
        render_mode=render_mode,
        client_options=client_options,
    )


def single_agent_env(
    server: str,
    scenario: str | PathLike[str] | None = None,
    *,
    sensor: int = 0,
    snapshot: World | None = None,
    settings_toml: str = "",
    window: int | None = None,
    decision_interval: float | None = None,
    reward: Mapping[str, float | bool] | None = None,
    full_control: bool = False,
    action_type: str = "discrete",
    render_mode: str | None = None,
    client_options: Mapping[str, Any] | None = None,
) -> MarcopoloEnv:
    """A Gymnasium `Env` controlling sensor `sensor`, every other sensor on
    AUTO; the other arguments as `parallel_env`'s."""
    return MarcopoloEnv(
        server,
        scenario,
        sensor=sensor,
        snapshot=snapshot,
        settings_toml=settings_toml,
        window=window,
        decision_interval=decision_interval,
        reward=reward,
        full_control=full_control,
        action_type=action_type,
        render_mode=render_mode,
        client_options=client_options,
    )


__all__ = ["MarcopoloEnv", "MarcopoloParallelEnv", "parallel_env", "single_agent_env"]
