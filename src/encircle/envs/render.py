"""Frames of a game as RGB arrays, blitted on the animator's canvas.

The frames are drawn by :class:`encircle.viz.animate.SceneCanvas`, the canvas the MP4
and GIF animations use: the static scene (obstacles, world box, axes, title) is drawn
once per layout (the title names who drives each side: a strategy, or the learner, e.g.
``forest: learned pursuers vs voronoi-centroid``) and every frame only redraws the moving artists — the current cells,
box E, hull, the last 4 s of trails, the robots, a time and phase label, and the capture
ring once captured. A new canvas is made only when an episode's layout (obstacles,
world box) differs from the last one's. ``python benchmarks/render.py`` times a frame
against drawing the figure afresh with :func:`encircle.viz.static.plot_scene`.
"""

from __future__ import annotations

import numpy as np

from ..sim.loop import CAPTURED as STATUS_CAPTURED

__all__ = ["RenderedGame", "Renderer"]


def _same_layout(a, b) -> bool:
    if a is b:
        return True
    if a.world != b.world or len(a.obstacles) != len(b.obstacles):
        return False
    return all(np.array_equal(p, q) for p, q in zip(a.obstacles, b.obstacles))


class Renderer:
    """Draws a :class:`~encircle.envs.game.PursuitGame` into an off-screen canvas.

    ``frame(game)`` returns an (H, W, 3) uint8 array. size : height [in]; dpi : pixels
    per inch; trail : seconds of trail; pad : margin around the world box [m] (robots
    beyond the view are clipped).
    """

    def __init__(self, size: float = 6.4, dpi: int = 64, trail: float = 4.0, pad: float = 0.5):
        self.size, self.dpi, self.trail, self.pad = size, dpi, trail, pad
        self.canvas = None

    def _canvas_for(self, game):
        from ..viz.animate import SceneCanvas, scene_title

        sc = game.scenario
        if self.canvas is not None and _same_layout(self.canvas.scenario, sc):
            return self.canvas
        w = sc.world
        start = np.vstack([game.pursuers, game.evaders])
        lo = np.minimum(start.min(axis=0), (w.xmin, w.ymin)) - self.pad
        hi = np.maximum(start.max(axis=0), (w.xmax, w.ymax)) + self.pad
        title = scene_title(sc, *game.drivers(), game.world.scenario.dynamics)
        self.canvas = SceneCanvas(sc, (lo[0], lo[1], hi[0], hi[1]), title, size=self.size, dpi=self.dpi)
        return self.canvas

    def frame(self, game) -> np.ndarray:
        from ..viz.frames import PHASE_NAMES

        canvas = self._canvas_for(game)
        n, m, k, dt = game.n, game.m, game.k, game.scenario.dt
        if game.done:
            cells: tuple[np.ndarray, ...] = (np.zeros((0, 2)),) * (n + m)
            box, label = None, game.outcome
        else:
            p_plan, _ = game.plans()
            cells, box = game.cells(), p_plan.info.get("box")
            label = PHASE_NAMES.get(int(p_plan.info.get("phase", -1)), "")
        rec = game.world.recorder
        lo = max(0, k - max(1, round(self.trail / dt)))
        evaders = rec.evader[lo : k + 1, None, :] if rec.several is None else rec.several["evaders"][lo : k + 1]
        trail = np.concatenate([rec.pursuers[lo : k + 1], evaders], axis=1)
        text = f"t = {k * dt:5.1f} s" + (f"   {label}" if label else "")
        if m == 1:
            captured = game.outcome == "captured"
            return canvas.draw(game.pursuers, game.evader, cells, box, trail, text, captured=captured)
        captured = game.world.status == STATUS_CAPTURED
        return canvas.draw(
            game.pursuers, game.evaders, cells, box, trail, text, captured=captured, in_game=game.in_game
        )

    def close(self) -> None:
        if self.canvas is not None:
            self.canvas.fig.clear()
            self.canvas = None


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
