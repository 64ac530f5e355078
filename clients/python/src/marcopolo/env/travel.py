"""Environments that travel: what an env is when it is pickled, copied or
forked, and how it ends when nobody closes it.

An env pickles as its settings (the server address or "local", the
scenario's text, the options) and the state of its seed generator, never
its connection: unpickling it, `copy.deepcopy` and `copy.copy` each build a
new env with those settings, on its own connection, which plays its own
game from its first `reset()`. A fork (multiprocessing's default start on
Linux) copies the env's memory instead; its `GameSession` sees that it runs
in another process and leaves the parent's game and connection alone (the
child's first `reset()` opens its own). Two processes never step one game.

An env that is closed, collected, or alive at the interpreter's exit closes
its game, so abandoned copies never hold games against the server's
`--max-games`; a local server is its process's own and stops with it
(`marcopolo.local`)."""

from __future__ import annotations

import os
import weakref
from collections.abc import Callable
from typing import Any


def rebuilt(cls: type, settings: dict[str, Any], generator: Any) -> Any:
    """An env of class `cls` built from its `settings` (the keywords its
    constructor took), its seed generator restored: what `pickle.loads` and
    `copy.deepcopy` call."""
    env = cls(**settings)
    env._restore_generator(generator)
    return env


def closer(env: object, close: Callable[[], None]) -> weakref.finalize:
    """Calls `close` when `env` is collected or at the interpreter's exit,
    in the process that made it only (a fork's copy leaves its parent's
    game alone); errors then are dropped: the server may be gone already.
    Call the result to run it now, `detach()` to cancel it."""
    return weakref.finalize(env, _close_quietly, close, os.getpid())


def _close_quietly(close: Callable[[], None], owner: int) -> None:
    if os.getpid() != owner:
        return
    try:
        close()
    except Exception:  # noqa: BLE001 - nothing to report to at collection or exit
        pass
