"""`render_mode="human"`: the game's picture in a matplotlib window,
redrawn after every `reset` and `step` (PettingZoo's and Gymnasium's
convention: `render()` then shows the frame and returns None).

With an interactive backend the window is shown and matplotlib's event
loop runs for one frame's time (1 / `render_fps` s); with a non-interactive
one (Agg, headless: MPLBACKEND=Agg) the figure is drawn and nothing is
shown, so the same code runs in tests and on servers. Closing the window
opens a new one at the next frame."""

from __future__ import annotations

from typing import Any

import numpy as np


class HumanWindow:
    """One figure showing the latest frame."""

    def __init__(self, title: str, fps: float) -> None:
        try:
            import matplotlib.pyplot as plt
        except ImportError as missing:
            raise ImportError(
                "render_mode='human' draws with matplotlib, which is missing: "
                "pip install 'marcopolo-tracking[plot]'"
            ) from missing
        self._plt = plt
        self._title = title
        self._pause_s = 1.0 / fps
        self.figure: Any = None
        self._image: Any = None
        #: The frame shown last, (height, width, 3) uint8; None before the first.
        self.frame: np.ndarray | None = None

    def show(self, frame: np.ndarray) -> None:
        """Shows `frame`, in a new figure the first time (or after the
        window was closed), else in place of the one before."""
        plt = self._plt
        if self.figure is None or not plt.fignum_exists(self.figure.number):
            height, width = frame.shape[:2]
            dpi = 100
            self.figure = plt.figure(figsize=(width / dpi, height / dpi), dpi=dpi)
            manager = self.figure.canvas.manager
            if manager is not None:
                manager.set_window_title(self._title)
            axes = self.figure.add_axes((0.0, 0.0, 1.0, 1.0))
            axes.set_axis_off()
            self._image = axes.imshow(frame, interpolation="nearest")
        else:
            self._image.set_data(frame)
        self.frame = frame
        if interactive(self.figure):
            self.figure.canvas.draw_idle()
            plt.pause(self._pause_s)
        else:
            self.figure.canvas.draw()

    def close(self) -> None:
        """Closes the figure; again is a no-op."""
        if self.figure is not None:
            self._plt.close(self.figure)
            self.figure = None


def interactive(figure: Any) -> bool:
    """Whether `figure`'s canvas belongs to an interactive backend (a
    window system), not Agg, SVG, PDF or another file-only one."""
    return getattr(type(figure.canvas), "required_interactive_framework", None) is not None
