"""Frames of a game as RGB arrays, drawn by :func:`encircle.viz.static.plot_scene`."""

from __future__ import annotations

import numpy as np

__all__ = ["RenderedGame", "Renderer"]


class Renderer:
    """Draws a :class:`~encircle.envs.game.PursuitGame` into an off-screen figure.

    ``frame(game)`` returns an (H, W, 3) uint8 array; the figure is made once and reused.
    """

    def __init__(self, size_inches: float = 5.0, dpi: int = 80):
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        self.figure = Figure(figsize=(size_inches, size_inches), dpi=dpi)
        self.canvas = FigureCanvasAgg(self.figure)
        self.ax = self.figure.add_subplot(1, 1, 1)

    def frame(self, game) -> np.ndarray:
        from ..viz.static import plot_scene

        self.ax.clear()
        box = game.plans()[0].info.get("box") if not game.done else None
        cells = game.cells() if not game.done else ()
        plot_scene(game.scenario, game.pursuers, game.evader, cells, box, ax=self.ax)
        self.ax.set_title(f"{game.scenario.name}, t = {game.k * game.scenario.dt:.1f} s, {game.outcome}")
        self.canvas.draw()
        return np.asarray(self.canvas.buffer_rgba())[..., :3].copy()

    def close(self) -> None:
        self.figure.clear()


class RenderedGame:
    """``render`` and ``close`` for an env that holds a ``game`` and a ``render_mode``:
    frames of ``render_mode="rgb_array"`` come from a :class:`Renderer` made on first use."""

    _renderer: Renderer | None = None

    def render(self):
        if self.render_mode is None:
            return None
        if self._renderer is None:
            self._renderer = Renderer()
        return self._renderer.frame(self.game)

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
