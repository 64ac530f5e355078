"""The part of an environment that talks to the server: a `Client`, what
each episode's game is created with, the current `Game`, and its pictures
(`rgb_array` returned, `human` shown). Both environments own one; the
episode's bookkeeping (agents, seeds, spaces) is theirs.

A session knows the process it was made in: copied into another by a
fork, it drops (without closing) the parent's game, connection and window,
and opens its own connection; that process's first `start` plays its own
game (`travel.py`)."""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from os import PathLike
from typing import Any

import gymnasium
import numpy as np

from .. import _fork
from ..client import Client
from ..errors import ServiceError
from ..game import Action, Game, Spaces, Step
from ..world import World
from .human import HumanWindow
from .spaces import check_action_type

#: The render modes of both environments.
RENDER_MODES = ["human", "rgb_array"]
#: Frames per second of `render_mode="human"` (the envs' metadata).
RENDER_FPS = 4


def check_modes(render_mode: str | None, action_type: str) -> None:
    """An environment's `render_mode` and `action_type` are known ones."""
    if render_mode is not None and render_mode not in RENDER_MODES:
        raise ValueError(f"render_mode: expected None, 'human' or 'rgb_array', got {render_mode!r}")
    check_action_type(action_type)


def server_address(server: object) -> str:
    """An environment's `server`: "HOST:PORT", or "local" (also for None)."""
    if server is None:
        return "local"
    if not isinstance(server, str):
        raise TypeError(f"server: expected 'HOST:PORT' or 'local', got {type(server).__name__}")
    if server.endswith(".toml"):
        raise ValueError(
            f"server: expected 'HOST:PORT' or 'local', got {server!r}, a scenario file; "
            "give it as scenario= (or as the second argument)"
        )
    return server


def scenario_text(scenario: str | PathLike[str] | None, scenario_toml: str | None) -> str | None:
    """The scenario an env plays, as text: the file `scenario` read once
    (every episode plays the file as it was), or `scenario_toml` itself."""
    if scenario is not None and scenario_toml is not None:
        raise ValueError("scenario, scenario_toml: give one, not both")
    if scenario is None:
        return scenario_toml
    try:
        with open(scenario) as f:
            return f.read()
    except OSError as e:
        raise ValueError(f"scenario: cannot read {scenario}: {e.strerror}") from None


def check_seed(seed: object) -> None:
    """A `reset` seed is None or a game's seed, 0 to 2**64 - 1."""
    if seed is None:
        return
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not 0 <= int(seed) < 2**64:
        raise ValueError(f"seed: expected None or a whole number in 0 to 2**64 - 1, got {seed!r}")


class GameSession:
    """Creates each episode's game on `server` and steps it.

    The constructor creates a game and closes it at once (two when every
    sensor is controlled: the first counts them), to learn the spaces
    before the first `reset` (Gymnasium and PettingZoo ask for them first);
    any error in the arguments is raised there, naming the field.
    """

    def __init__(
        self,
        server: str | None,
        *,
        render_mode: str | None,
        scenario_toml: str | None,
        snapshot: World | None,
        settings_toml: str,
        controlled: Sequence[int] | None,
        window: int | None,
        decision_interval: float | None,
        reward: Mapping[str, float | bool] | None,
        full_control: bool,
        client_options: Mapping[str, Any] | None,
    ) -> None:
        self._render_mode = render_mode
        # Made first, so that a missing matplotlib fails before anything starts.
        self._window = HumanWindow("marcopolo", RENDER_FPS) if render_mode == "human" else None
        self._address = server_address(server)
        self._client_options = dict(client_options or {})
        client = Client(self._address, **self._client_options)
        self._client: Client | None = client
        self._pid = os.getpid()
        self._create: dict[str, Any] = {
            "decision_interval": decision_interval,
            "window": window,
            "reward": reward,
            "full_control": full_control,
        }
        if snapshot is not None:
            self._create.update(snapshot=snapshot, settings_toml=settings_toml)
        elif scenario_toml is not None:
            self._create["scenario_toml"] = scenario_toml
        self.game: Game | None = None
        try:
            if controlled is None:
                # The sensors are the scenario's: a first game says how many.
                with client.create_game(controlled=[], **self._creating()) as first:
                    controlled = range(len(first.spaces.kinds))
            self.controlled: tuple[int, ...] = tuple(controlled)
            # The game as every episode's will be, so whatever the server
            # refuses in it (a window too large for the sensors) is refused now.
            with client.create_game(controlled=list(self.controlled), **self._creating()) as probe:
                self.spaces: Spaces = probe.spaces
        except BaseException:
            client.close()
            raise

    def _creating(self) -> dict[str, Any]:
        if "scenario_toml" not in self._create and "snapshot" not in self._create:
            raise ValueError("scenario (or scenario_toml), snapshot: give one")
        return self._create

    def _in_own_process(self) -> None:
        """After a fork, in the child: the game, the connection and the
        window are the parent's; leave them to it and connect anew."""
        if os.getpid() == self._pid:
            return
        _fork.check()
        self._pid = os.getpid()
        self.game = None
        self._window = HumanWindow("marcopolo", RENDER_FPS) if self._render_mode == "human" else None
        self._client = None

    def start(self, seed: int) -> Game:
        """A new game with `seed` (0 to 2**64 - 1), the previous one closed."""
        self._in_own_process()
        self.end()
        if self._client is None:
            self._client = Client(self._address, **self._client_options)
        self.game = self._client.create_game(controlled=list(self.controlled), seed=seed, **self._creating())
        self.spaces = self.game.spaces
        return self.game

    def step(self, actions: Mapping[int, Action]) -> Step:
        if os.getpid() != self._pid:
            self._in_own_process()
            raise RuntimeError(
                "this env was copied into a new process (a fork) mid-episode; "
                "the episode is its parent's: call reset() to play its own"
            )
        if self.game is None:
            raise RuntimeError("step before reset: call reset() first")
        return self.game.step(actions)

    def render(self) -> np.ndarray | None:
        """The picture, for an env made with `render_mode="rgb_array"`;
        shown, and None, for `"human"`; None, with Gymnasium's warning,
        for one made without."""
        if self._render_mode is None:
            gymnasium.logger.warn(
                "render() without a render_mode: make the env with render_mode='rgb_array' or 'human'"
            )
            return None
        self._in_own_process()
        if self.game is None:
            raise RuntimeError("render before reset: call reset() first")
        frame = self.game.render()
        if self._window is None:
            return frame
        self._window.show(frame)
        return None

    def shown(self) -> None:
        """After a reset or a step: the frame, in `human` mode."""
        if self._window is not None:
            self.render()

    @property
    def window(self) -> HumanWindow | None:
        """The `human` mode's window (None in the other modes)."""
        return self._window

    def end(self) -> None:
        """Closes the current game; one the server already dropped (its
        idle timeout) is gone anyway."""
        game, self.game = self.game, None
        if game is not None:
            try:
                game.close()
            except ServiceError as e:
                if e.code.name != "NOT_FOUND":
                    raise

    def close(self) -> None:
        if os.getpid() != self._pid:
            # A fork's copy that never played: all it holds is its parent's.
            self._pid, self.game, self._client, self._window = os.getpid(), None, None, None
            return
        try:
            self.end()
        finally:
            if self._window is not None:
                self._window.close()
            if self._client is not None:
                self._client.close()
                self._client = None
