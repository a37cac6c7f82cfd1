"""The canvas animations and environment renders draw on: the static scene drawn once,
each frame's moving artists blitted over it (:class:`SceneCanvas`), in the palette of
:mod:`encircle.viz.style`."""

from __future__ import annotations

import numpy as np

from .style import (
    BOX_COLOUR,
    OBSTACLE_COLOUR,
    OKABE_ITO,
    PURSUER_COLOUR,
    WINDOW_COLOUR,
    WORLD_COLOUR,
    evader_colour,
    evader_marker,
    scale_bar,
)

__all__ = ["SceneCanvas", "scene_title"]


class SceneCanvas:
    """A figure of one scenario whose static part is drawn once and blitted.

    The world box, the escape window, the obstacles, the axes, a scale bar (at
    ``scale_loc``) and the title are drawn once; :meth:`draw` restores that background
    and draws the moving artists of one frame: sensing discs, cells, box E (one per
    evader's group when there are several evaders, in its colour), hull, the assignment
    lines, fading trails, robots (and headings), the evaders, the capture rings and a label.

    limits : (x_lo, y_lo, x_hi, y_hi) [m] of the view; size : frame height [in], the
    width follows the view's aspect ratio; dpi : pixels per inch (both pixel sizes are
    rounded to even numbers, as H.264 needs). ``width``, ``height`` : the frame's pixel size.
    """

    def __init__(self, scenario, limits, title: str, *, size: float = 6.4, dpi: int = 100,
                 scale_loc: str = "lower right"):
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.collections import LineCollection
        from matplotlib.colors import to_rgb
        from matplotlib.figure import Figure
        from matplotlib.patches import Circle, Polygon, Rectangle

        sc = self.scenario = scenario
        n, m = sc.pursuers.size, sc.evader.size  # several evaders: a cell, a box E and a trail each
        x0, y0, x1, y1 = limits
        # The figure takes the view's aspect ratio (within 1:2 and 2:1); ``size`` is its height.
        ratio = float(np.clip((x1 - x0) / (y1 - y0), 0.5, 2.0))
        h_px = 2 * round(size * dpi / 2)
        w_px = 2 * round(size * dpi * (0.12 + 0.86 * ratio) / 2)
        self.fig = Figure(figsize=(w_px / dpi, h_px / dpi), dpi=dpi)
        self.canvas = FigureCanvasAgg(self.fig)
        left = 0.1 * h_px / w_px
        ax = self.fig.add_axes((left, 0.085, 1.0 - left - 0.02 * h_px / w_px, 0.85))
        self.ax = ax
        ax.set_xlim(x0, x1)
        ax.set_ylim(y0, y1)
        ax.set_aspect("equal", adjustable="box")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        # Shrink the title to the frame's width (a character is about 0.55 em wide).
        ax.set_title(title, fontsize=min(12.0, 0.9 * w_px / (len(title) * 0.55 * dpi / 72)))
        for o in sc.obstacles:
            ax.add_patch(Polygon(o, closed=True, fc=OBSTACLE_COLOUR, ec="0.3", lw=0.6, zorder=2))
        w = sc.world
        ax.add_patch(Rectangle((w.xmin, w.ymin), w.xmax - w.xmin, w.ymax - w.ymin, fill=False, ec=WORLD_COLOUR, lw=0.8))
        if sc.escape is not None:
            e = sc.escape
            ax.add_patch(Rectangle((e.xmin, e.ymin), e.xmax - e.xmin, e.ymax - e.ymin, fill=False, ec=WINDOW_COLOUR,
                                   ls="-.", lw=0.7))  # fmt: skip
        scale_bar(ax, x1 - x0, scale_loc)

        def live(artist):
            artist.set_animated(True)
            return artist

        r_s = sc.sensing.range if sc.sensing is not None else None
        self.sensing_discs = [
            live(ax.add_patch(Circle((0, 0), r_s, fc=OKABE_ITO["sky blue"], alpha=0.07, ec="none", zorder=0.5)))
            for _ in range(n + m if r_s is not None else 0)
        ]
        alpha = 0.09 if m > 1 else 0.16
        self.cell_patches = [
            live(ax.add_patch(Polygon(np.zeros((3, 2)), closed=True, fc=c, ec=c, alpha=alpha, lw=0.6, zorder=1)))
            for c in [PURSUER_COLOUR] * n + [evader_colour(j) for j in range(m)]
        ]
        self.box = live(ax.add_patch(Rectangle((0, 0), 1, 1, fill=False, ec=BOX_COLOUR, ls="--", lw=0.8, zorder=3)))
        self.group_boxes = [
            live(ax.add_patch(Rectangle((0, 0), 1, 1, fill=False, ec=evader_colour(j), ls="--", lw=0.9, zorder=3)))
            for j in range(m if m > 1 else 0)
        ]
        (self.hull,) = ax.plot([], [], ls=":", color=PURSUER_COLOUR, lw=1.0, zorder=3, animated=True)
        self.assignment_lines = live(ax.add_collection(LineCollection([], lw=0.8, alpha=0.8, zorder=3.5)))
        self.trails = live(ax.add_collection(LineCollection([], lw=1.2, zorder=3)))
        self.robots = [
            live(ax.add_patch(Circle((0, 0), r, fc=PURSUER_COLOUR, ec="k", lw=0.6, zorder=4)))
            for r in sc.pursuers.radii
        ]
        self.heading_lines = live(ax.add_collection(LineCollection([], color="k", lw=1.0, zorder=4)))
        self.evaders = [
            ax.plot([], [], marker=evader_marker(j), ms=9, color=evader_colour(j), mec="k", mew=0.7, ls="none",
                    zorder=5, animated=True)[0]
            for j in range(m)
        ]  # fmt: skip
        self.capture_rings = [
            live(ax.add_patch(Circle((0, 0), sc.capture_radius, fill=False, ec=evader_colour(j), lw=1.2, ls="--",
                                     zorder=5)))
            for j in range(m)
        ]  # fmt: skip
        self.label = ax.text(
            0.02, 0.98, "", transform=ax.transAxes, va="top", ha="left", fontsize=10, zorder=6, animated=True,
            bbox={"boxstyle": "round", "fc": "white", "ec": "0.6", "alpha": 0.85},
        )
        self.canvas.draw()
        self.background = self.canvas.copy_from_bbox(self.fig.bbox)
        self.width, self.height = self.canvas.get_width_height()
        self._trail_rgb = np.array([to_rgb(PURSUER_COLOUR)] * n + [to_rgb(evader_colour(j)) for j in range(m)])
        self._evader_rgba = np.array([(*to_rgb(evader_colour(j)), 0.8) for j in range(m)])

    def draw(
        self, P, e, cells, box, trail, text: str, captured=False, headings=None, group_boxes=None, *,
        assignment=None, in_game=None,
    ) -> np.ndarray:
        """One frame as an RGB array (H, W, 3) uint8.

        P : (n, 2) positions [m]; e : (2,) the evader, or (m, 2) every evader; cells :
        n + m polygons (k, 2) (pursuers, then the evaders; fewer than 3 vertices hides
        one); box : (4,) E, or None to hide it (hidden with several evaders, whose groups'
        boxes are ``group_boxes`` (m, 4), a non-finite row hiding one); trail : (L, n + m, 2)
        the last L positions of every robot, oldest first; captured : bool, or (m,) bool
        per evader: draw its capture ring; headings : (n,) [rad] or None; assignment :
        (n,) the evader each pursuer chases (a line to it), or None; in_game : (m,) bool,
        the evaders still in the game (the others lose their cell, box and sensing disc).
        """
        from ..geometry.polygon import convex_hull

        n = P.shape[0]
        E = np.atleast_2d(e)
        m = len(E)
        several = bool(self.group_boxes)
        in_game = np.ones(m, dtype=bool) if in_game is None else np.asarray(in_game, dtype=bool)
        shown = np.r_[np.ones(n, dtype=bool), in_game]
        for patch, poly, show in zip(self.cell_patches, cells, shown):
            patch.set_visible(len(poly) >= 3 and bool(show))
            if patch.get_visible():
                patch.set_xy(poly)
        for patch, q, show in zip(self.sensing_discs, np.vstack([P, E]), shown):
            patch.set_visible(bool(show))
            patch.set_center(q)
        self.box.set_visible(box is not None and not several)
        if box is not None and not several:
            self.box.set_bounds(box[0], box[1], box[2] - box[0], box[3] - box[1])
        for g, patch in enumerate(self.group_boxes):
            gb = None if group_boxes is None else group_boxes[g]
            patch.set_visible(gb is not None and bool(np.all(np.isfinite(gb))) and bool(in_game[g]))
            if patch.get_visible():
                patch.set_bounds(gb[0], gb[1], gb[2] - gb[0], gb[3] - gb[1])
        self.hull.set_visible(not several)
        if n >= 3 and not several:
            h = convex_hull(P)
            loop = np.vstack([P[h], P[h[:1]]])
            self.hull.set_data(loop[:, 0], loop[:, 1])
        chased = [] if assignment is None or not several else [
            (i, int(j)) for i, j in enumerate(assignment) if 0 <= j < m and in_game[j]
        ]  # fmt: skip
        self.assignment_lines.set_segments([np.stack([P[i], E[j]]) for i, j in chased])
        self.assignment_lines.set_color(self._evader_rgba[[j for _, j in chased]] if chased else "none")
        if trail.shape[0] >= 2:
            segs = np.stack([trail[:-1], trail[1:]], axis=2)  # (L-1, n+m, 2, 2)
            L = segs.shape[0]
            alpha = np.linspace(0.05, 0.9, L)
            colours = np.empty((L, trail.shape[1], 4))
            colours[..., :3] = self._trail_rgb[None, :, :]
            colours[..., 3] = alpha[:, None]
            self.trails.set_segments(segs.reshape(-1, 2, 2))
            self.trails.set_color(colours.reshape(-1, 4))
        else:
            self.trails.set_segments([])
        for patch, p in zip(self.robots, P):
            patch.set_center(p)
        if headings is not None:
            radii = np.asarray(self.scenario.pursuers.radii)
            tips = P + 2.5 * radii[:, None] * np.c_[np.cos(headings), np.sin(headings)]
            self.heading_lines.set_segments(np.stack([P, tips], axis=1))
        rings = np.broadcast_to(np.asarray(captured, dtype=bool), (m,))
        for line, ring, q, ring_on in zip(self.evaders, self.capture_rings, E, rings):
            line.set_data([q[0]], [q[1]])
            ring.set_visible(bool(ring_on))
            ring.set_center(q)
        self.label.set_text(text)
        self.canvas.restore_region(self.background)
        for artist in (*self.sensing_discs, *self.cell_patches, self.box, *self.group_boxes, self.hull,
                       self.assignment_lines, self.trails, *self.robots, self.heading_lines, *self.evaders,
                       *self.capture_rings, self.label):  # fmt: skip
            self.ax.draw_artist(artist)
        return np.asarray(self.canvas.buffer_rgba())[..., :3].copy()


def scene_title(scenario, pursuers: str, evader: str, dynamics: str = "single") -> str:
    """The title of a frame: scenario, strategies and (when not single) the dynamics."""
    title = f"{scenario.name}: {pursuers} vs {evader}"
    return title + (f" ({dynamics})" if dynamics != "single" else "")
