"""`marcopolo_v0`: the game packaged as PettingZoo's own environments are
(`from pettingzoo.butterfly import pistonball_v6` has the same three):

- `parallel_env(...)`: the `ParallelEnv` (`MarcopoloParallelEnv`);
- `raw_env(...)`: the AEC env, PettingZoo's `parallel_to_aec` of it,
  without wrappers;
- `env(...)`: `raw_env` in PettingZoo's usual wrappers (out-of-bounds
  actions asserted for the Discrete actions, order of calls enforced).

Each takes `parallel_env`'s arguments (`server`, `scenario`, options).
The `_v0` is the environment's version: a change that alters what an
episode does with the same seed and settings gets a new module."""

from __future__ import annotations

from os import PathLike
from typing import Any

from gymnasium.spaces import Discrete
from pettingzoo import AECEnv
from pettingzoo.utils import wrappers
from pettingzoo.utils.conversions import parallel_to_aec_wrapper

from .parallel import MarcopoloParallelEnv


def parallel_env(
    server: str | None = None, scenario: str | PathLike[str] | None = None, **options: Any
) -> MarcopoloParallelEnv:
    """The game as a PettingZoo `ParallelEnv` (`MarcopoloParallelEnv`'s
    arguments)."""
    return MarcopoloParallelEnv(server, scenario, **options)


def raw_env(server: str | None = None, scenario: str | PathLike[str] | None = None, **options: Any) -> AECEnv:
    """The game as a PettingZoo AEC env: the agents act in turn within each
    decision interval, which plays once the last of them has acted."""
    return parallel_to_aec_wrapper(parallel_env(server, scenario, **options))


def env(server: str | None = None, scenario: str | PathLike[str] | None = None, **options: Any) -> AECEnv:
    """`raw_env` in PettingZoo's wrappers: `AssertOutOfBoundsWrapper` (with
    the Discrete actions) and `OrderEnforcingWrapper`."""
    aec = raw_env(server, scenario, **options)
    if all(isinstance(aec.action_space(a), Discrete) for a in aec.possible_agents):
        aec = wrappers.AssertOutOfBoundsWrapper(aec)
    return wrappers.OrderEnforcingWrapper(aec)


__all__ = ["env", "parallel_env", "raw_env"]
