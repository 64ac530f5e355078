"""The Gymnasium spaces of a marcopolo game and the conversions both ways:
a `Game`'s observation into one agent's Dict, an agent's action (a flat
`Discrete(10)` or a `Dict`) into an `Action`. Shared by the PettingZoo and
the Gymnasium environment; nothing here talks to a server."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

import numpy as np
from gymnasium import spaces

from ..game import MODES, Action, Direction, Event, Observation, Spaces

#: The flat actions: AUTO, STAY, then MOVE in each `Direction` (east first,
#: counter-clockwise).
DISCRETE_ACTIONS = 2 + len(Direction)
# The flat action's meaning, by index: AUTO, STAY, then MOVE per direction.
_DISCRETE = (Action.AUTO, Action.STAY, *(Action.move(d) for d in Direction))

#: The Dict action's `action` values.
DICT_KINDS = ("auto", "stay", "move", "goto")

#: Per channel: the lowest and highest value a window cell takes. The gain
#: G_j is a difference of two probabilities; delivered detections per cell
#: have no bound.
_CHANNEL_LOW = {"free": 0.0, "gain": -1.0, "p_r": 0.0, "others": 0.0, "detections": 0.0}
_CHANNEL_HIGH = {"free": 1.0, "gain": 1.0, "p_r": 1.0, "others": 1.0, "detections": np.inf}


def observation_space(game: Spaces) -> spaces.Dict:
    """One agent's observation: its window, its position, its mode and the
    team's scalars (time s, P_S^k, area coverage)."""
    w = game.window
    low = np.stack([np.full((w, w), _CHANNEL_LOW[c], np.float32) for c in game.channels])
    high = np.stack([np.full((w, w), _CHANNEL_HIGH[c], np.float32) for c in game.channels])
    return spaces.Dict(
        {
            "window": spaces.Box(low=low, high=high, dtype=np.float32),
            "position": spaces.Box(
                low=np.array(game.low, np.float32), high=np.array(game.high, np.float32), dtype=np.float32
            ),
            "mode": spaces.Discrete(len(MODES)),
            "scalars": spaces.Box(
                low=np.zeros(3, np.float32),
                high=np.array([game.duration, 1.0, 1.0], np.float32),
                dtype=np.float32,
            ),
        }
    )


def check_action_type(action_type: str) -> None:
    if action_type not in ("discrete", "dict"):
        raise ValueError(f"action_type: expected 'discrete' or 'dict', got {action_type!r}")


def action_space(game: Spaces, action_type: str) -> spaces.Space[Any]:
    """`"discrete"`: `Discrete(10)` (0 AUTO, 1 STAY, 2–9 MOVE east,
    north-east, …, south-east). `"dict"`: `{"action": Discrete(4)` (AUTO,
    STAY, MOVE, GOTO)`, "direction": Discrete(8), "goal": Box}` over the
    grid's bounding box (a GOTO goal must lie on a free cell of the
    sensor's kind, or the server refuses the step)."""
    check_action_type(action_type)
    if action_type == "discrete":
        return spaces.Discrete(DISCRETE_ACTIONS)
    return spaces.Dict(
        {
            "action": spaces.Discrete(len(DICT_KINDS)),
            "direction": spaces.Discrete(len(Direction)),
            "goal": spaces.Box(
                low=np.array(game.low, np.float32), high=np.array(game.high, np.float32), dtype=np.float32
            ),
        }
    )


def agent_observation(team: Observation, sensor: int) -> dict[str, Any]:
    """Sensor `sensor`'s Dict observation."""
    s = team.sensors[sensor]
    return {
        "window": s.window,
        "position": s.position.copy(),
        "mode": MODES.index(s.mode),
        "scalars": np.array([team.time, team.p_track_k, team.area_coverage], np.float32),
    }


#: The `observation` option's values.
OBSERVATIONS = ("dict", "box")


def observation_form(
    observation: str,
) -> tuple[Callable[[Spaces], spaces.Space[Any]], Callable[[Observation, int, Spaces], Any]]:
    """The `observation` option ("dict" or "box") as its space and the
    function that cuts one sensor's observation from the team's."""
    from .box import box_space, to_box

    if observation == "dict":
        return observation_space, lambda team, sensor, game: agent_observation(team, sensor)
    if observation == "box":
        return box_space, lambda team, sensor, game: to_box(agent_observation(team, sensor), game)
    raise ValueError(f"observation: expected 'dict' or 'box', got {observation!r}")


def to_action(value: Any, action_type: str, name: str) -> Action:
    """An agent's action as the game's; errors name the agent (`name`)."""
    if action_type == "discrete":
        return _DISCRETE[_index(value, DISCRETE_ACTIONS, name)]
    if not isinstance(value, dict) or set(value) != {"action", "direction", "goal"}:
        raise ValueError(f"{name}: expected a dict with keys action, direction, goal, got {value!r}")
    kind = DICT_KINDS[_index(value["action"], len(DICT_KINDS), f"{name}['action']")]
    if kind == "auto":
        return Action.AUTO
    if kind == "stay":
        return Action.STAY
    if kind == "move":
        return Action.move(_index(value["direction"], len(Direction), f"{name}['direction']"))
    goal = np.asarray(value["goal"], dtype=np.float64)
    if goal.shape != (2,) or not np.all(np.isfinite(goal)):
        raise ValueError(f"{name}['goal']: expected two finite numbers (x, y), got {value['goal']!r}")
    return Action.goto(goal[0], goal[1])


def _index(value: Any, n: int, name: str) -> int:
    if isinstance(value, np.ndarray) and value.shape == ():
        value = value.item()
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise ValueError(f"{name}: expected an integer in 0 to {n - 1}, got {value!r}")
    if not 0 <= int(value) < n:
        raise ValueError(f"{name}: {int(value)} is not in 0 to {n - 1}")
    return int(value)


def event_dict(event: Event) -> dict[str, Any]:
    """An event as plain data (infos hold these)."""
    return dataclasses.asdict(event)
