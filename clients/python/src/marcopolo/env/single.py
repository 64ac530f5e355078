"""`MarcopoloEnv`: the game as a Gymnasium `Env` for one sensor, every
other sensor on the paper's policy (AUTO)."""

from __future__ import annotations

from collections.abc import Mapping
from os import PathLike
from typing import Any

import gymnasium
import numpy as np

from ..errors import ServiceError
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


class MarcopoloEnv(gymnasium.Env):  # type: ignore[misc]
    """A Gymnasium `Env` of a game held by `server` ("HOST:PORT", or
    "local", also when left out) in which this env steps sensor `sensor`
    and every other sensor plays AUTO. The other arguments are
    `MarcopoloParallelEnv`'s. Registered as `marcopolo/Sensor-v0` for
    `gymnasium.make`. It pickles and copies as its settings, as
    `MarcopoloParallelEnv` does."""

    metadata = {"render_modes": RENDER_MODES, "render_fps": RENDER_FPS}

    def __init__(
        self,
        server: str | None = None,
        scenario: str | PathLike[str] | None = None,
        *,
        scenario_toml: str | None = None,
        sensor: int = 0,
        snapshot: World | None = None,
        settings_toml: str = "",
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
        if isinstance(sensor, bool) or not isinstance(sensor, (int, np.integer)):
            raise ValueError(f"sensor: expected a sensor id, got {sensor!r}")
        self.render_mode = render_mode
        self.sensor = int(sensor)
        self._action_type = action_type
        text = scenario_text(scenario, scenario_toml)
        self._settings: dict[str, Any] = {
            "server": server,
            "scenario_toml": text,
            "sensor": self.sensor,
            "snapshot": snapshot,
            "settings_toml": settings_toml,
            "window": window,
            "decision_interval": decision_interval,
            "reward": None if reward is None else dict(reward),
            "full_control": full_control,
            "action_type": action_type,
            "observation": observation,
            "render_mode": render_mode,
            "client_options": None if client_options is None else dict(client_options),
        }
        try:
            self._session = GameSession(
                server,
                render_mode=render_mode,
                scenario_toml=text,
                snapshot=snapshot,
                settings_toml=settings_toml,
                controlled=[self.sensor],
                window=window,
                decision_interval=decision_interval,
                reward=reward,
                full_control=full_control,
                client_options=client_options,
            )
        except (ServiceError, ValueError) as e:
            # The one controlled sensor is this env's `sensor` argument.
            raise _renamed(e, "controlled[0]", "sensor") from None
        spaces = self._session.spaces
        self.observation_space = space_of(spaces)
        self.action_space = action_space(spaces, action_type)
        self._kind = spaces.kinds[self.sensor]
        self._over = True
        self._closer = travel.closer(self, self._session.close)

    def __reduce__(self) -> tuple[Any, ...]:
        generator = (self._np_random, self._np_random_seed)
        return (travel.rebuilt, (type(self), self._settings, generator))

    def _restore_generator(self, generator: tuple[np.random.Generator | None, int | None]) -> None:
        self._np_random, self._np_random_seed = generator

    @property
    def game_spaces(self) -> Spaces:
        """The game's grid, window and timing (`marcopolo.game.Spaces`): what
        turns a window cell into a point (`origin`, `cell`)."""
        return self._session.spaces

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, Any], dict[str, Any]]:
        """A new episode: `seed` plays `marcopolo sim --seed SEED`'s game;
        without one the next seed comes from `np_random` (seeded by the last
        seed given, or from the system's entropy). `options` is accepted and
        not read."""
        check_seed(seed)
        super().reset(seed=seed)
        game_seed = seed if seed is not None else int(self.np_random.integers(0, 2**63))
        game = self._session.start(game_seed)
        self._over = False
        self._session.shown()
        return self._observe(game.observation, self.sensor, game.spaces), self._info()

    def _info(self) -> dict[str, Any]:
        return {"sensor": self.sensor, "kind": self._kind, "events": []}

    def step(self, action: Any) -> tuple[dict[str, Any], float, bool, bool, dict[str, Any]]:
        if self._over:
            raise RuntimeError("the episode is over (or never began): call reset()")
        played = self._session.step({self.sensor: to_action(action, self._action_type, "action")})
        info = self._info()
        info["events"] = [event_dict(e) for e in played.events if e.sensor == self.sensor]
        if played.summary is not None:
            info["summary"] = played.summary
        self._over = played.truncated or played.terminated
        observation = self._observe(played.observation, self.sensor, self._session.spaces)
        reward = float(played.observation.sensors[self.sensor].reward)
        self._session.shown()
        return observation, reward, played.terminated, played.truncated, info

    def render(self) -> np.ndarray | None:
        """The Figure 2 picture of the game now, (height, width, 3) uint8,
        with `render_mode="rgb_array"`; shown, and None, with `"human"`;
        None (and a warning) without."""
        return self._session.render()

    def close(self) -> None:
        """Ends the episode's game on the server and the connection."""
        self._closer.detach()
        self._session.close()


def _renamed(error: ServiceError | ValueError, old: str, new: str) -> ServiceError | ValueError:
    """`error` with the field `old` called `new`."""
    if isinstance(error, ServiceError):
        if error.field != old:
            return error
        return ServiceError(error.code, error.message.replace(old, new, 1), new, error.description)
    return ValueError(str(error).replace(old, new, 1))
