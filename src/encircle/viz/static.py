"""Paper-style static figures. matplotlib is imported lazily; every function takes ``ax=None``.

Style (paper Fig. 3): obstacles grey, pursuers blue circles, evader red triangle,
OA-ECBVCs shaded blue and the evader's cell red, the box E dashed, the pursuers' hull
dotted.

=====================  ==============================================================
paper                  function
=====================  ==============================================================
Fig. 3 trajectories    :func:`plot_trajectory`
Fig. 3a / 3b           :func:`plot_snapshots` (the scene at chosen times, side by side)
Fig. 4a d_mo, d_mp     :func:`plot_distances` (with the safety radii)
=====================  ==============================================================
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ..outputs import atomic_write, check_output

__all__ = [
    "FIGURE_SUFFIXES",
    "check_figure_path",
    "new_figure",
    "plot_distances",
    "plot_scene",
    "plot_snapshots",
    "plot_trajectory",
    "save_figure",
    "trajectory_limits",
]

PURSUER_COLOUR = "tab:blue"
EVADER_COLOUR = "tab:red"
OBSTACLE_COLOUR = "0.55"
BOX_COLOUR = "0.2"

#: The figure formats :func:`save_figure` writes (matplotlib's, chosen by extension).
FIGURE_SUFFIXES = (".png", ".pdf", ".svg", ".eps", ".ps", ".jpg", ".jpeg", ".tif", ".tiff")


def check_figure_path(path: str | Path) -> Path:
    """``path`` if a figure can be written there (a :data:`FIGURE_SUFFIXES` extension,
    a writable directory; :func:`encircle.outputs.check_output`), else an InputError."""
    return check_output(path, FIGURE_SUFFIXES, "figure")


def new_figure(ncols: int = 1, size: float = 6.4):
    """A (figure, axes) pair without pyplot's global state; axes is one Axes or a list."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(size * ncols, size))
    FigureCanvasAgg(fig)
    axes = [fig.add_subplot(1, ncols, i + 1) for i in range(ncols)]
    return fig, axes[0] if ncols == 1 else axes


def _axes(ax):
    if ax is None:
        _, ax = new_figure()
    return ax


def trajectory_limits(traj, pad: float = 0.5) -> tuple[float, float, float, float]:
    """(x_lo, y_lo, x_hi, y_hi) [m] holding the world box and every recorded position
    (pursuers may leave the world box), padded by ``pad``."""
    w = traj.scenario.world
    pts = np.concatenate([np.asarray(traj.pursuers).reshape(-1, 2), np.asarray(traj.evader_positions).reshape(-1, 2)])
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    lo = np.minimum(pts.min(axis=0), (w.xmin, w.ymin)) - pad
    hi = np.maximum(pts.max(axis=0), (w.xmax, w.ymax)) + pad
    return float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])


def _scene_limits(scenario, pursuers, evader, pad: float = 0.5):
    w = scenario.world
    pts = np.vstack([np.asarray(pursuers).reshape(-1, 2), np.asarray(evader).reshape(-1, 2)])
    lo = np.minimum(pts.min(axis=0), (w.xmin, w.ymin)) - pad
    hi = np.maximum(pts.max(axis=0), (w.xmax, w.ymax)) + pad
    return float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])


def plot_scene(
    scenario, pursuers, evader, cells=(), box=None, ax=None, show_hull: bool = True, limits=None, headings=None
):
    """Draw obstacles, robots (scaled to their radii), cells, box E and the hull.

    pursuers : (n, 2); evader : (2,); cells : n + 1 arrays (k, 2) (pursuers, then the
    evader), may be empty; box : (4,) [x_lo, y_lo, x_hi, y_hi] or None; limits : (4,)
    view [m], default the world box and the robots; headings : (n,) [rad] or None.
    Several evaders: evader (m, 2), cells n + m arrays, box (m, 4) (one E per group,
    NaN rows skipped), no hull. Returns ax.
    """
    from matplotlib.patches import Circle, Polygon, Rectangle

    from ..geometry.polygon import convex_hull

    ax = _axes(ax)
    pursuers = np.asarray(pursuers, dtype=np.float64)
    evader = np.asarray(evader, dtype=np.float64)
    for o in scenario.obstacles:
        ax.add_patch(Polygon(o, closed=True, fc=OBSTACLE_COLOUR, ec="0.3", lw=0.6, zorder=2))
    n = len(pursuers)
    for i, c in enumerate(cells):
        if len(c) >= 3:
            colour = PURSUER_COLOUR if i < n else EVADER_COLOUR
            ax.add_patch(Polygon(c, closed=True, fc=colour, ec=colour, alpha=0.18, lw=0.8, zorder=1))
    for b in np.atleast_2d(box) if box is not None else ():
        if np.all(np.isfinite(b)):
            ax.add_patch(Rectangle((b[0], b[1]), b[2] - b[0], b[3] - b[1], fill=False, ec=BOX_COLOUR, ls="--", lw=0.8))
    if show_hull and n >= 3 and evader.ndim == 1:
        h = convex_hull(pursuers)
        loop = np.vstack([pursuers[h], pursuers[h[:1]]])
        ax.plot(loop[:, 0], loop[:, 1], ls=":", color=PURSUER_COLOUR, lw=1.0, zorder=3)
    for p, r in zip(pursuers, scenario.pursuers.radii):
        ax.add_patch(Circle(p, r, fc=PURSUER_COLOUR, ec="navy", lw=0.6, zorder=4))
    if headings is not None:
        tips = pursuers + 2.5 * np.asarray(scenario.pursuers.radii)[:, None] * np.c_[np.cos(headings), np.sin(headings)]
        for p, q in zip(pursuers, tips):
            ax.plot([p[0], q[0]], [p[1], q[1]], color="navy", lw=1.0, zorder=4)
    for e in np.atleast_2d(evader):
        ax.plot(*e, marker="^", ms=9, color=EVADER_COLOUR, mec="darkred", zorder=5, ls="none")
    x0, y0, x1, y1 = limits if limits is not None else _scene_limits(scenario, pursuers, evader)
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    return ax


def _sample(traj, time: float) -> int:
    """The sample nearest ``time`` [s], clamped to the trajectory."""
    return int(np.clip(np.rint(time / traj.scenario.dt), 0, traj.steps))


def plot_trajectory(traj, metrics=None, ax=None, k: int | None = None, frames=None):
    """The paper's Fig. 3: trajectories up to sample ``k`` (default: the end), the cells
    of sample k shaded (recomputed with the planner's kernels, :mod:`encircle.viz.frames`),
    box E dashed, the hull dotted. ``frames`` : a precomputed ``FrameCells``. Returns ax."""
    from .frames import frame_cells, optional_array

    ax = _axes(ax)
    k = traj.steps if k is None else int(np.clip(k, 0, traj.steps))
    fc = frames if frames is not None else frame_cells(traj)
    P, E = traj.pursuers, traj.evader
    for i in range(P.shape[1]):
        ax.plot(P[: k + 1, i, 0], P[: k + 1, i, 1], color=PURSUER_COLOUR, lw=1.0, alpha=0.8)
    several = traj.evaders is not None
    if several:
        E = traj.evaders
        for j in range(E.shape[1]):
            ax.plot(E[: k + 1, j, 0], E[: k + 1, j, 1], color=EVADER_COLOUR, lw=1.2)
    else:
        ax.plot(E[: k + 1, 0], E[: k + 1, 1], color=EVADER_COLOUR, lw=1.2)
    headings = optional_array(traj, "pursuer_headings", "headings")
    plot_scene(
        traj.scenario,
        P[k],
        E[k],
        fc.polygons(k),
        fc.group_boxes[k] if several and fc.group_boxes is not None else fc.boxes[k],
        ax=ax,
        limits=trajectory_limits(traj),
        headings=headings[k] if headings is not None and headings.shape[:2] == P.shape[:2] else None,
    )
    title = f"{traj.scenario.name}, t = {traj.t[k]:.1f} s"
    if metrics is not None and k == traj.steps:
        title += f" — {metrics.outcome}"
    ax.set_title(title)
    return ax


def plot_snapshots(traj, times: Sequence[float], metrics=None, ax=None):
    """The scene at each of ``times`` [s] side by side, trajectories so far drawn
    (paper Fig. 3a/3b). ax : a sequence of len(times) axes, or None for a new row.
    Returns the list of axes."""
    from .frames import frame_cells

    times = list(times)
    if not times:
        raise ValueError("plot_snapshots: times must not be empty")
    if ax is None:
        _, axes = new_figure(len(times), size=4.8)
        axes = axes if isinstance(axes, list) else [axes]
    else:
        axes = list(np.atleast_1d(ax))
        if len(axes) != len(times):
            raise ValueError(f"plot_snapshots: {len(times)} times but {len(axes)} axes")
    fc = frame_cells(traj)
    for a, time in zip(axes, times):
        plot_trajectory(traj, metrics, ax=a, k=_sample(traj, time), frames=fc)
    return axes


def plot_distances(traj, ax=None):
    """d_mo (centre to nearest obstacle, Eq. 3) and d_mp (closest pursuer pair, Eq. 4)
    over time, with the safety radii they must stay above: max_i r_i for d_mo and
    max_{i≠j} r_i + r_j for d_mp (paper Fig. 4a). Returns ax."""
    from .frames import clearances

    ax = _axes(ax)
    c = clearances(traj)
    radii = np.asarray(traj.scenario.pursuers.radii)
    d_mo, d_mp = c.d_mo, c.d_mp
    if np.all(np.isfinite(d_mo)):
        ax.plot(traj.t, d_mo, color="tab:green", lw=1.2, label="$d_{mo}$ (obstacles)")
        ax.axhline(radii.max(), color="tab:green", ls="--", lw=0.9, label=f"$r_i$ = {radii.max():.2f} m")
    if radii.size >= 2:
        pair = np.sort(radii)[-2:].sum()
        ax.plot(traj.t, d_mp, color="tab:purple", lw=1.2, label="$d_{mp}$ (pursuers)")
        ax.axhline(pair, color="tab:purple", ls=":", lw=0.9, label=f"$r_i + r_j$ = {pair:.2f} m")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("distance [m]")
    ax.set_ylim(bottom=0.0)
    ax.set_title(f"{traj.scenario.name}: collision distances")
    ax.legend(loc="upper right", fontsize="small")
    ax.grid(True, lw=0.3, alpha=0.5)
    return ax


def save_figure(ax, path: str | Path, dpi: int = 150) -> Path:
    """Save the figure holding ``ax`` (an Axes or a sequence of them) to ``path``
    (atomically, its format by extension, :data:`FIGURE_SUFFIXES`) and close it."""
    path = check_figure_path(path)
    first = ax[0] if isinstance(ax, (list, tuple, np.ndarray)) else ax
    fig = first.figure
    fig.tight_layout()
    with atomic_write(path) as tmp:
        fig.savefig(tmp, dpi=dpi)
    try:
        import matplotlib.pyplot as plt

        plt.close(fig)  # a figure made by pyplot; a no-op for ours
    except Exception:  # pragma: no cover - no GUI backend available
        pass
    return Path(path)
