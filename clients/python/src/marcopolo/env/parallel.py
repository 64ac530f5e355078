"""`MarcopoloParallelEnv`: the game as a PettingZoo `ParallelEnv`. Its
agents are the controlled sensors (`"sensor_3"` is sensor 3), all acting
at once each decision interval; the others play the paper's policy."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from os import PathLike
from typing import Any

import gymnasium
import numpy as np
from pettingzoo import ParallelEnv

from ..game import Spaces
from ..world import World
from . import travel
from .session import RENDER_FPS, RENDER_MODES, GameSession, check_modes, check_seed, scenario_text
from .spaces import (
    action_space,
    event_dict,
    observation_form,
    to_action,
)


def agent_name(sensor: int) -> str:
    return f"sensor_{sensor}"


class MarcopoloParallelEnv(ParallelEnv):  # type: ignore[misc]
    """A PettingZoo `ParallelEnv` of a game held by `server`: "HOST:PORT",
    or "local" (also when left out) for the process's local server
    (`marcopolo.Client()`'s).

    Args:
        scenario: a scenario file (TOML), read once here; or
        scenario_toml: the scenario's text; or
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
        observation: "dict" (default: window, position, mode, scalars) or
            "box" (all of it in one float32 vector with finite bounds;
            `marcopolo.env.box`).
        render_mode: None, "rgb_array" (`render()` returns the picture) or
            "human" (every `reset` and `step` shows it in a matplotlib
            window; `render()` shows it and returns None).
        client_options: `marcopolo.Client` keywords (`ca_file`, `token`, …).

    The env pickles, and copies, as its settings: the copy plays its own
    game on its own connection (`marcopolo.env.travel`). Closing it, or
    dropping the last reference to it, closes its game.

    Raises:
        ServiceError: the server refused the game (the field it names).
        ValueError: an argument is malformed (named).
    """

    metadata = {"name": "marcopolo_v0", "render_modes": RENDER_MODES, "render_fps": RENDER_FPS}

    def __init__(
        self,
        server: str | None = None,
        scenario: str | PathLike[str] | None = None,
        *,
        scenario_toml: str | None = None,
        snapshot: World | None = None,
        settings_toml: str = "",
        controlled: Sequence[int] | None = None,
        window: int | None = None,
        decision_interval: float | None = None,
        reward: Mapping[str, float | bool] | None = None,
        full_control: bool = False,
        action_type: str = "discrete",
        observation: str = "dict",
        render_mode: str | None = None,
        client_options: Mapping[str, Any] | None = None,
    ) -> None:
        check_modes(render_mode, action_type)
        space_of, self._observe = observation_form(observation)
        self.render_mode = render_mode
        self._action_type = action_type
        text = scenario_text(scenario, scenario_toml)
        self._settings: dict[str, Any] = {
            "server": server,
            "scenario_toml": text,
            "snapshot": snapshot,
            "settings_toml": settings_toml,
            "controlled": None if controlled is None else list(controlled),
            "window": window,
            "decision_interval": decision_interval,
            "reward": None if reward is None else dict(reward),
            "full_control": full_control,
            "action_type": action_type,
            "observation": observation,
            "render_mode": render_mode,
            "client_options": None if client_options is None else dict(client_options),
        }
        self._session = GameSession(
            server,
            render_mode=render_mode,
            scenario_toml=text,
            snapshot=snapshot,
            settings_toml=settings_toml,
            controlled=controlled,
            window=window,
            decision_interval=decision_interval,
            reward=reward,
            full_control=full_control,
            client_options=client_options,
        )
        spaces = self._session.spaces
        self._sensor = {agent_name(j): j for j in self._session.controlled}
        self.possible_agents = list(self._sensor)
        self.agents: list[str] = []
        self._action_spaces = {a: action_space(spaces, action_type) for a in self.possible_agents}
        self._observation_spaces = {a: space_of(spaces) for a in self.possible_agents}
        self._kinds = spaces.kinds
        self._rng: np.random.Generator | None = None
        self._closer = travel.closer(self, self._session.close)

    def __reduce__(self) -> tuple[Any, ...]:
        return (travel.rebuilt, (type(self), self._settings, self._rng))

    def _restore_generator(self, generator: np.random.Generator | None) -> None:
        self._rng = generator

    def observation_space(self, agent: str) -> gymnasium.spaces.Space[Any]:
        return self._observation_spaces[agent]

    def action_space(self, agent: str) -> gymnasium.spaces.Space[Any]:
        return self._action_spaces[agent]

    @property
    def game_spaces(self) -> Spaces:
        """The game's grid, window and timing (`marcopolo.game.Spaces`): what
        turns a window cell into a point (`origin`, `cell`)."""
        return self._session.spaces

    def sensor_of(self, agent: str) -> int:
        """The sensor id of `agent`."""
        return self._sensor[agent]

    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, Any], dict[str, Any]]:
        """A new episode: `seed` plays `marcopolo sim --seed SEED`'s game;
        without one the next seed comes from the env's generator (seeded by
        the last seed given, or from the system's entropy). `options` is
        accepted and not read."""
        check_seed(seed)
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        elif self._rng is None:
            self._rng = np.random.default_rng()
        game_seed = seed if seed is not None else int(self._rng.integers(0, 2**63))
        game = self._session.start(game_seed)
        self.agents = list(self.possible_agents)
        observations = {a: self._observe(game.observation, j, game.spaces) for a, j in self._sensor.items()}
        infos = {a: self._info(j) for a, j in self._sensor.items()}
        self._session.shown()
        return observations, infos

    def _info(self, sensor: int) -> dict[str, Any]:
        return {"sensor": sensor, "kind": self._kinds[sensor], "events": []}

    def step(
        self, actions: Mapping[str, Any]
    ) -> tuple[dict[str, Any], dict[str, float], dict[str, bool], dict[str, bool], dict[str, Any]]:
        if not self.agents:
            raise RuntimeError("the episode is over: call reset()")
        unknown = sorted(set(actions) - set(self.agents))
        if unknown:
            raise ValueError(f"actions: {unknown[0]!r} is not an agent of this episode ({self.agents})")
        missing = [a for a in self.agents if a not in actions]
        if missing:
            raise ValueError(f"actions: no action for {missing[0]!r}")
        given = {
            self._sensor[a]: to_action(actions[a], self._action_type, f"actions[{a!r}]") for a in self.agents
        }
        played = self._session.step(given)
        team = played.observation
        spaces = self._session.spaces
        observations = {a: self._observe(team, self._sensor[a], spaces) for a in self.agents}
        rewards = {a: float(team.sensors[self._sensor[a]].reward) for a in self.agents}
        terminations = {a: played.terminated for a in self.agents}
        truncations = {a: played.truncated for a in self.agents}
        infos = {}
        for a in self.agents:
            j = self._sensor[a]
            info = self._info(j)
            info["events"] = [event_dict(e) for e in played.events if e.sensor == j]
            if played.summary is not None:
                info["summary"] = played.summary
            infos[a] = info
        if played.truncated or played.terminated:
            self.agents = []
        self._session.shown()
        return observations, rewards, terminations, truncations, infos

    def render(self) -> np.ndarray | None:
        """The Figure 2 picture of the game now, (height, width, 3) uint8,
        with `render_mode="rgb_array"`; shown, and None, with `"human"`;
        None (and a warning) without."""
        return self._session.render()

    def close(self) -> None:
        """Ends the episode's game on the server and the connection."""
        self._closer.detach()
        self._session.close()
