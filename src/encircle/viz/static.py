"""Paper-style static figures. matplotlib is imported lazily; every function takes ``ax=None``.

Style (paper Fig. 3): obstacles grey, pursuers blue circles, evader red triangle,
OA-ECBVCs shaded blue and the evader's cell red, the pursuers' hull dotted.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["plot_scene", "plot_trajectory", "save_figure"]

PURSUER_COLOUR = "tab:blue"
EVADER_COLOUR = "tab:red"
OBSTACLE_COLOUR = "0.55"


def _axes(ax):
    if ax is None:
        import matplotlib

        if matplotlib.get_backend().lower() not in ("agg", "module://matplotlib_inline.backend_inline"):
            matplotlib.use("Agg", force=False)
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=(6.4, 6.4))
    return ax


def plot_scene(scenario, pursuers, evader, cells=(), box=None, ax=None, show_hull: bool = True):
    """Draw obstacles, robots (scaled to their radii), cells, box E and the hull.

    pursuers : (n, 2); evader : (2,); cells : n + 1 arrays (k, 2) (pursuers, then the
    evader), may be empty; box : (4,) [x_lo, y_lo, x_hi, y_hi] or None. Returns ax.
    """
    from matplotlib.patches import Circle, Polygon, Rectangle

    from ..geometry.polygon import convex_hull

    ax = _axes(ax)
    for o in scenario.obstacles:
        ax.add_patch(Polygon(o, closed=True, fc=OBSTACLE_COLOUR, ec="0.3", lw=0.6, zorder=2))
    n = len(pursuers)
    for i, c in enumerate(cells):
        if len(c) >= 3:
            colour = PURSUER_COLOUR if i < n else EVADER_COLOUR
            ax.add_patch(Polygon(c, closed=True, fc=colour, ec=colour, alpha=0.18, lw=0.8, zorder=1))
    if box is not None and np.all(np.isfinite(box)):
        ax.add_patch(
            Rectangle((box[0], box[1]), box[2] - box[0], box[3] - box[1], fill=False, ec="0.2", ls="--", lw=0.8)
        )
    if show_hull and n >= 3:
        h = convex_hull(pursuers)
        loop = np.vstack([pursuers[h], pursuers[h[:1]]])
        ax.plot(loop[:, 0], loop[:, 1], ls=":", color=PURSUER_COLOUR, lw=1.0, zorder=3)
    for p, r in zip(pursuers, scenario.pursuers.radii):
        ax.add_patch(Circle(p, r, fc=PURSUER_COLOUR, ec="navy", lw=0.6, zorder=4))
    ax.plot(*evader, marker="^", ms=9, color=EVADER_COLOUR, mec="darkred", zorder=5, ls="none")
    w = scenario.world
    ax.set_xlim(w.xmin, w.xmax)
    ax.set_ylim(w.ymin, w.ymax)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    return ax


def plot_trajectory(traj, metrics=None, ax=None, k: int | None = None):
    """The paper's Fig. 3: trajectories up to sample ``k`` (default: the end), the final
    cells shaded, the hull dotted. Returns ax."""
    ax = _axes(ax)
    k = traj.steps if k is None else int(k)
    P, E = traj.pursuers, traj.evader
    for i in range(P.shape[1]):
        ax.plot(P[: k + 1, i, 0], P[: k + 1, i, 1], color=PURSUER_COLOUR, lw=1.0, alpha=0.8)
    ax.plot(E[: k + 1, 0], E[: k + 1, 1], color=EVADER_COLOUR, lw=1.2)
    # The last plan (cells and E) was made at sample steps − 1.
    cells = traj.cells if k == traj.steps else ()
    box = traj.box[max(min(k, traj.steps - 1), 0)]
    plot_scene(traj.scenario, P[k], E[k], cells, box, ax=ax)
    title = f"{traj.scenario.name}, t = {traj.t[k]:.1f} s"
    if metrics is not None:
        title += f" — {metrics.outcome}"
    ax.set_title(title)
    return ax


def save_figure(ax, path: str | Path, dpi: int = 150) -> Path:
    """Save the figure holding ``ax`` to ``path`` and close it."""
    import matplotlib.pyplot as plt

    fig = ax.figure
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return Path(path)
