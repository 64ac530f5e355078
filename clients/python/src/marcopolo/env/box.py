"""The Box observation (`observation="box"`): one agent's observation as a
single float32 vector with finite bounds, for the libraries that take
nothing else (SuperSuit's vector envs and `flatten_v0`, most trainers),
and the functions that turn a Dict observation into it and back.

The vector holds, in order:

- the window, `[channel][row][col]` flattened (C·W·W values): `free`,
  `p_r` and `others` in [0, 1], `gain` in [-1, 1], and `detections` as
  d / (1 + d) in [0, 1) (the Dict's count d has no bound; this keeps its
  order and is undone by `to_dict`);
- the position x, y (m), within the grid's bounding box;
- time (s) in [0, duration], P_S^k and area coverage in [0, 1];
- the mode, one-hot over `marcopolo.game.MODES`.

Nothing here talks to a server."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces

from ..game import MODES, Spaces

#: Per channel: the bounds of its values in the Box (detections squashed).
_LOW = {"free": 0.0, "gain": -1.0, "p_r": 0.0, "others": 0.0, "detections": 0.0}
_HIGH = {"free": 1.0, "gain": 1.0, "p_r": 1.0, "others": 1.0, "detections": 1.0}
#: The features after the window: x, y, time, P_S^k, area coverage.
SCALARS = ("x", "y", "time", "p_track_k", "area_coverage")


def box_size(game: Spaces) -> int:
    """The Box's length: C·W·W + 5 + the number of modes."""
    return len(game.channels) * game.window**2 + len(SCALARS) + len(MODES)


def box_space(game: Spaces) -> spaces.Box:
    """One agent's Box observation space (every bound finite)."""
    cells = game.window**2
    low = np.concatenate(
        [
            np.repeat(np.array([_LOW[c] for c in game.channels], np.float32), cells),
            np.array([game.low[0], game.low[1], 0.0, 0.0, 0.0], np.float32),
            np.zeros(len(MODES), np.float32),
        ]
    )
    high = np.concatenate(
        [
            np.repeat(np.array([_HIGH[c] for c in game.channels], np.float32), cells),
            np.array([game.high[0], game.high[1], game.duration, 1.0, 1.0], np.float32),
            np.ones(len(MODES), np.float32),
        ]
    )
    return spaces.Box(low=low, high=high, dtype=np.float32)


def to_box(observation: dict[str, Any], game: Spaces) -> np.ndarray:
    """A Dict observation (`observation="dict"`) as the Box's vector."""
    window = np.array(observation["window"], np.float32, copy=True)
    if window.shape != (len(game.channels), game.window, game.window):
        raise ValueError(
            f"observation['window']: expected shape {(len(game.channels), game.window, game.window)}, "
            f"got {window.shape}"
        )
    detections = game.channels.index("detections")
    window[detections] = window[detections] / (1.0 + window[detections])
    mode = np.zeros(len(MODES), np.float32)
    mode[int(observation["mode"])] = 1.0
    return np.concatenate(
        [
            window.ravel(),
            np.asarray(observation["position"], np.float32).reshape(2),
            np.asarray(observation["scalars"], np.float32).reshape(3),
            mode,
        ]
    )


def to_dict(box: np.ndarray, game: Spaces) -> dict[str, Any]:
    """The Box's vector as the Dict observation (detections counted again,
    to float32 rounding)."""
    box = np.asarray(box, np.float32)
    if box.shape != (box_size(game),):
        raise ValueError(f"box: expected shape ({box_size(game)},), got {box.shape}")
    c, w = len(game.channels), game.window
    window = box[: c * w * w].reshape(c, w, w).copy()
    detections = game.channels.index("detections")
    window[detections] = window[detections] / (1.0 - window[detections])
    rest = box[c * w * w :]
    return {
        "window": window,
        "position": rest[0:2].copy(),
        "mode": int(np.argmax(rest[len(SCALARS) :])),
        "scalars": rest[2 : len(SCALARS)].copy(),
    }
