"""Paper-style static figures. matplotlib is imported lazily; every function takes ``ax=None``.

Style (paper Fig. 3), in the colour-blind-safe palette of :mod:`encircle.viz.style`:
obstacles grey, pursuers blue discs at their safety radius, the evader a vermillion
triangle (several evaders: a colour and a marker each, and a thin line from every
pursuer to the evader it chases), start positions hollow, OA-ECBVCs shaded blue and
each evader's cell in its colour, the box E dashed, the pursuers' hull dotted, the world
box solid and the escape window dash-dotted; at the end the capture disc r_c around
each evader and, with a ``sensing`` key, every robot's sensing disc R_s. A legend names
the strategies and every kind of artist; a scale bar gives metres.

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

import numpy as np

from .figure import FIGURE_SUFFIXES, check_figure_path, new_figure, save_figure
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

__all__ = [
    "FIGURE_SUFFIXES",
    "LABELS",
    "check_figure_path",
    "new_figure",
    "plot_distances",
    "plot_scene",
    "plot_snapshots",
    "plot_trajectory",
    "save_figure",
    "trajectory_limits",
]

#: Legend labels, one per kind of artist (tests and users find the entries by them).
LABELS = {
    "start": "start",
    "end": "end",
    "obstacles": "obstacles",
    "world": "world box",
    "escape": "escape window",
    "pursuer_cells": "pursuers' cells $V_i$ (OA-ECBVC)",
    "evader_cells": "evader's cell",
    "box": "box $E$",
    "hull": "pursuers' hull",
    "assignment": "pursuer → the evader it chases",
}

#: Width [in] added to a figure for the legend beside its map.
LEGEND_WIDTH = 2.9


def _axes(ax, extra_width: float = 0.0):
    if ax is None:
        _, ax = new_figure(extra_width=extra_width)
    return ax


def _limits(scenario, points, pad: float = 0.5) -> tuple[float, float, float, float]:
    """(x_lo, y_lo, x_hi, y_hi) [m] holding the world box and the finite ``points``, padded."""
    w = scenario.world
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    pts = np.vstack([pts[np.all(np.isfinite(pts), axis=1)], [(w.xmin, w.ymin), (w.xmax, w.ymax)]])
    lo, hi = pts.min(axis=0) - pad, pts.max(axis=0) + pad
    return float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])


def trajectory_limits(traj, pad: float = 0.5) -> tuple[float, float, float, float]:
    """(x_lo, y_lo, x_hi, y_hi) [m] holding the world box and every recorded position
    (pursuers may leave the world box), padded by ``pad``."""
    return _limits(traj.scenario, np.concatenate([np.reshape(traj.pursuers, (-1, 2)),
                                                  np.reshape(traj.evader_positions, (-1, 2))]), pad)  # fmt: skip


def _emptiest_corner(points, limits, avoid: tuple[str, ...] = ()) -> str:
    """The corner of the view (a matplotlib ``loc``, none of ``avoid``) with the fewest
    ``points`` near it."""
    x0, y0, x1, y1 = limits
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    fx, fy = (pts[:, 0] - x0) / (x1 - x0), (pts[:, 1] - y0) / (y1 - y0)
    corners = {
        "lower left": (fx < 0.3) & (fy < 0.12),
        "lower right": (fx > 0.7) & (fy < 0.12),
        "upper left": (fx < 0.3) & (fy > 0.88),
        "upper right": (fx > 0.7) & (fy > 0.88),
    }
    return min((c for c in corners if c not in avoid), key=lambda c: int(corners[c].sum()))


def _outline(ax, box, label: str, **style) -> None:
    from matplotlib.patches import Rectangle

    x0, y0, x1, y1 = box
    ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, label=label, **style))


def plot_scene(
    scenario,
    pursuers,
    evader,
    cells=(),
    box=None,
    ax=None,
    show_hull: bool = True,
    limits=None,
    headings=None,
    *,
    assignment=None,
    in_game=None,
    capture: bool = False,
    sensing: bool = True,
):
    """Draw the world box and escape window, obstacles, robots (scaled to their radii),
    cells, box E and the hull, with a label on the first artist of each kind
    (:data:`LABELS`) and a scale bar.

    pursuers : (n, 2); evader : (2,); cells : n + 1 arrays (k, 2) (pursuers, then the
    evader), may be empty; box : (4,) [x_lo, y_lo, x_hi, y_hi] or None; limits : (4,)
    view [m], default the world box and the robots; headings : (n,) [rad] or None;
    capture : draw the capture disc r_c around every evader; sensing : draw every robot's
    sensing disc R_s when the scenario has a ``sensing`` range.
    Several evaders: evader (m, 2), cells n + m arrays, box (m, 4) (one E per group,
    NaN rows skipped), no hull; assignment : (n,) the evader each pursuer chases (a line
    from the pursuer to it), in_game : (m,) bool, the evaders still in the game (the
    others lose their cell). Returns ax.
    """
    from matplotlib.patches import Circle, Polygon

    from ..geometry.polygon import convex_hull

    ax = _axes(ax)
    pursuers = np.asarray(pursuers, dtype=np.float64)
    evader = np.asarray(evader, dtype=np.float64)
    evaders = np.atleast_2d(evader)
    several = evader.ndim == 2
    m = len(evaders)
    in_game = np.ones(m, dtype=bool) if in_game is None else np.asarray(in_game, dtype=bool)
    w = scenario.world
    _outline(ax, (w.xmin, w.ymin, w.xmax, w.ymax), LABELS["world"], ec=WORLD_COLOUR, lw=1.0, zorder=1.5)
    if scenario.escape is not None:
        e = scenario.escape
        _outline(ax, (e.xmin, e.ymin, e.xmax, e.ymax), LABELS["escape"], ec=WINDOW_COLOUR, ls="-.", lw=0.9,
                 zorder=1.5)  # fmt: skip
    for i, o in enumerate(scenario.obstacles):
        label = LABELS["obstacles"] if i == 0 else None
        ax.add_patch(Polygon(o, closed=True, fc=OBSTACLE_COLOUR, ec="0.3", lw=0.6, zorder=2, label=label))
    n = len(pursuers)
    alpha = 0.09 if several else 0.16
    labelled = set()
    for i, c in enumerate(cells):
        j = i - n
        if len(c) < 3 or (j >= 0 and not in_game[j]):
            continue
        kind = "pursuer_cells" if j < 0 else "evader_cells"
        colour = PURSUER_COLOUR if j < 0 else evader_colour(j)
        label = None if kind in labelled else LABELS[kind] + ("s" if kind == "evader_cells" and several else "")
        labelled.add(kind)
        ax.add_patch(Polygon(c, closed=True, fc=colour, ec=colour, alpha=alpha, lw=0.6, zorder=1, label=label,
                             gid=kind.replace("_cells", "-cell")))  # fmt: skip
    for j, b in enumerate(np.atleast_2d(box) if box is not None else ()):
        if np.all(np.isfinite(b)) and (not several or in_game[j]):
            colour = evader_colour(j) if several else BOX_COLOUR
            label = None if "box" in labelled else LABELS["box"] + (" of each group" if several else "")
            labelled.add("box")
            _outline(ax, b, label, ec=colour, ls="--", lw=0.9, zorder=3)
    if show_hull and n >= 3 and not several:
        h = convex_hull(pursuers)
        loop = np.vstack([pursuers[h], pursuers[h[:1]]])
        ax.plot(loop[:, 0], loop[:, 1], ls=":", color=PURSUER_COLOUR, lw=1.0, zorder=3, label=LABELS["hull"])
    if several and assignment is not None:
        first = True
        for p, j in zip(pursuers, np.asarray(assignment, dtype=int)):
            if 0 <= j < m and in_game[j]:
                ax.plot(*np.c_[p, evaders[j]], color=evader_colour(j), lw=0.8, alpha=0.8, zorder=3.5,
                        label=LABELS["assignment"] if first else None, gid="assignment")  # fmt: skip
                first = False
    for p, r in zip(pursuers, scenario.pursuers.radii):
        ax.add_patch(Circle(p, r, fc=PURSUER_COLOUR, ec="k", lw=0.6, zorder=4, gid="pursuer"))
    if headings is not None:
        tips = pursuers + 2.5 * np.asarray(scenario.pursuers.radii)[:, None] * np.c_[np.cos(headings), np.sin(headings)]
        for p, q in zip(pursuers, tips):
            ax.plot([p[0], q[0]], [p[1], q[1]], color="k", lw=1.0, zorder=4)
    for j, e in enumerate(evaders):
        ax.plot(*e, marker=evader_marker(j), ms=9, color=evader_colour(j), mec="k", mew=0.7, zorder=5, ls="none",
                gid="evader")  # fmt: skip
    if capture:
        for j, e in enumerate(evaders):
            ax.add_patch(Circle(e, scenario.capture_radius, fill=False, ec=evader_colour(j), lw=1.1, ls="--",
                                zorder=5, gid="capture-disc"))  # fmt: skip
    r_s = scenario.sensing.range if scenario.sensing is not None else None
    if sensing and r_s is not None:
        for q in [*pursuers, *evaders[in_game]]:
            ax.add_patch(Circle(q, r_s, fc=OKABE_ITO["sky blue"], alpha=0.06, ec="none", zorder=0.5, gid="sensing"))
            ax.add_patch(Circle(q, r_s, fill=False, ec=OKABE_ITO["sky blue"], lw=0.6, ls=":", zorder=0.6,
                                gid="sensing"))  # fmt: skip
    x0, y0, x1, y1 = limits if limits is not None else _limits(scenario, np.vstack([pursuers, evaders]))
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    return ax


def _sample(traj, time: float) -> int:
    """The sample nearest ``time`` [s], clamped to the trajectory."""
    return int(np.clip(np.rint(time / traj.scenario.dt), 0, traj.steps))


def _robot_entries(ax, traj, k: int, metrics) -> None:
    """Legend proxies (empty lines) for the robots, their start and their end, first in
    the legend: "n pursuers: STRATEGY", "evader: STRATEGY" (or one per evader)."""
    meta = traj.meta if isinstance(traj.meta, dict) else {}
    n = traj.pursuers.shape[1]
    ax.plot([], [], color=PURSUER_COLOUR, lw=1.0, marker="o", mec="k", ms=7,
            label=f"{n} pursuer{'s' if n != 1 else ''}: {meta.get('pursuers', 'pursuers')}")  # fmt: skip
    strategy = meta.get("evader", "evader")
    if traj.evaders is None:
        ax.plot([], [], color=evader_colour(0), lw=1.2, marker=evader_marker(0), mec="k", ms=8,
                label=f"evader: {strategy}")  # fmt: skip
    else:
        status = np.asarray(traj.evader_status)[k]
        for j in range(traj.evaders.shape[1]):
            state = {1: ", captured", 2: ", escaped"}.get(int(status[j]), "")
            ax.plot([], [], color=evader_colour(j), lw=1.2, marker=evader_marker(j), mec="k", ms=8,
                    label=f"evader {j}: {strategy}{state}")  # fmt: skip
    ax.plot([], [], ls="none", marker="o", mfc="none", mec="0.3", ms=7, label=LABELS["start"])
    end = LABELS["end"] if k == traj.steps else f"at t = {traj.t[k]:.1f} s"
    ax.plot([], [], ls="none", marker="o", color="0.3", mec="k", ms=7, label=end)
    if k == traj.steps:
        ax.plot([], [], ls="none", marker="o", mfc="none", mec="0.3", ms=11,
                label=f"capture disc $r_c$ = {traj.scenario.capture_radius:g} m")  # fmt: skip
    s = traj.scenario.sensing
    if s is not None and s.range is not None:
        ax.plot([], [], ls="none", marker="o", mfc=OKABE_ITO["sky blue"], alpha=0.5, mec="none", ms=11,
                label=f"sensing disc $R_s$ = {s.range:g} m, communication: {s.communication}")  # fmt: skip


def plot_trajectory(traj, metrics=None, ax=None, k: int | None = None, frames=None, legend: bool = True):
    """The paper's Fig. 3: trajectories up to sample ``k`` (default: the end) from
    their start (hollow markers), the cells of sample k shaded (recomputed with the
    planner's kernels, :mod:`encircle.viz.frames`), box E dashed, the hull dotted, the
    world box and escape window; at the end the capture disc. ``frames`` : a
    precomputed ``FrameCells``; legend : a legend beside the axes naming the strategies.
    A new figure (ax None) is made wide enough for the legend. Returns ax."""
    from .frames import frame_cells, optional_array

    ax = _axes(ax, extra_width=LEGEND_WIDTH if legend else 0.0)
    k = traj.steps if k is None else int(np.clip(k, 0, traj.steps))
    fc = frames if frames is not None else frame_cells(traj)
    if legend:
        _robot_entries(ax, traj, k, metrics)
    P = traj.pursuers
    for i in range(P.shape[1]):
        ax.plot(P[: k + 1, i, 0], P[: k + 1, i, 1], color=PURSUER_COLOUR, lw=1.0, alpha=0.75)
    ax.plot(P[0, :, 0], P[0, :, 1], ls="none", marker="o", mfc="white", mec=PURSUER_COLOUR, ms=5, zorder=4,
            gid="start")  # fmt: skip
    several = traj.evaders is not None
    E = traj.evaders if several else traj.evader[:, None, :]
    for j in range(E.shape[1]):
        ax.plot(E[: k + 1, j, 0], E[: k + 1, j, 1], color=evader_colour(j), lw=1.3)
        ax.plot(*E[0, j], ls="none", marker=evader_marker(j), mfc="white", mec=evader_colour(j), ms=7, zorder=4,
                gid="start")  # fmt: skip
    headings = optional_array(traj, "pursuer_headings", "headings")
    limits = trajectory_limits(traj)
    plot_scene(
        traj.scenario,
        P[k],
        traj.evaders[k] if several else traj.evader[k],
        fc.polygons(k),
        fc.group_boxes[k] if several and fc.group_boxes is not None else fc.boxes[k],
        ax=ax,
        limits=limits,
        headings=headings[k] if headings is not None and headings.shape[:2] == P.shape[:2] else None,
        assignment=fc.assignment[k] if several and fc.assignment is not None else None,
        in_game=np.asarray(traj.evader_status)[k] == 0 if several else None,
        capture=k == traj.steps,
    )
    crowd = [P[: k + 1].reshape(-1, 2), E[: k + 1].reshape(-1, 2), *traj.scenario.obstacles]
    scale_bar(ax, limits[2] - limits[0], _emptiest_corner(np.concatenate(crowd), limits))
    title = f"{traj.scenario.name}, t = {traj.t[k]:.1f} s"
    if metrics is not None and k == traj.steps:
        title += f" — {metrics.outcome}"
    dynamics = traj.scenario.dynamics
    if dynamics != "single":
        title += f" ({dynamics})"
    ax.set_title(title)
    if legend:
        _place_legend(ax, *ax.get_legend_handles_labels())
    return ax


def _place_legend(ax, handles, labels) -> None:
    """The legend of a map, beside it on the right."""
    ax.legend(handles, labels, loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize="small", frameon=False,
              borderaxespad=0.0)  # fmt: skip


def plot_snapshots(traj, times: Sequence[float], metrics=None, ax=None):
    """The scene at each of ``times`` [s] side by side, trajectories so far drawn
    (paper Fig. 3a/3b), one legend beside the last naming what any panel shows. ax : a sequence of len(times) axes,
    or None for a new row. Returns the list of axes."""
    from .frames import frame_cells

    times = list(times)
    if not times:
        raise ValueError("plot_snapshots: times must not be empty")
    if ax is None:
        _, axes = new_figure(len(times), size=4.8, extra_width=LEGEND_WIDTH)
        axes = axes if isinstance(axes, list) else [axes]
    else:
        axes = list(np.atleast_1d(ax))
        if len(axes) != len(times):
            raise ValueError(f"plot_snapshots: {len(times)} times but {len(axes)} axes")
    fc = frame_cells(traj)
    for i, (a, time) in enumerate(zip(axes, times)):
        plot_trajectory(traj, metrics, ax=a, k=_sample(traj, time), frames=fc, legend=i == len(times) - 1)
    # One legend for every panel: what only an earlier panel shows (an assignment, a box E) too.
    handles, labels = axes[-1].get_legend_handles_labels()
    for a in axes[:-1]:
        for handle, label in zip(*a.get_legend_handles_labels()):
            if label not in labels:
                handles.append(handle)
                labels.append(label)
    _place_legend(axes[-1], handles, labels)
    return axes


def plot_distances(traj, ax=None):
    """d_mo (centre to nearest obstacle, Eq. 3) and d_mp (closest pursuer pair, Eq. 4)
    over time, with the safety radii they must stay above: max_i r_i for d_mo and
    max_{i≠j} r_i + r_j for d_mp (paper Fig. 4a). Returns ax."""
    from .frames import clearances

    if ax is None:
        _, ax = new_figure(size=4.8, extra_width=3.4)  # a time series: wide
    c = clearances(traj)
    radii = np.asarray(traj.scenario.pursuers.radii)
    d_mo, d_mp = c.d_mo, c.d_mp
    obstacle_colour, pair_colour = OKABE_ITO["bluish green"], OKABE_ITO["reddish purple"]
    if np.all(np.isfinite(d_mo)):
        ax.plot(traj.t, d_mo, color=obstacle_colour, lw=1.2, label="$d_{mo}$ (obstacles)")
        ax.axhline(radii.max(), color=obstacle_colour, ls="--", lw=0.9, label=f"$r_i$ = {radii.max():.2f} m")
    if radii.size >= 2:
        pair = np.sort(radii)[-2:].sum()
        ax.plot(traj.t, d_mp, color=pair_colour, lw=1.2, label="$d_{mp}$ (pursuers)")
        ax.axhline(pair, color=pair_colour, ls=":", lw=0.9, label=f"$r_i + r_j$ = {pair:.2f} m")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("distance [m]")
    ax.set_ylim(bottom=0.0)
    meta = traj.meta if isinstance(traj.meta, dict) else {}
    strategies = f" ({meta['pursuers']})" if "pursuers" in meta else ""
    ax.set_title(f"{traj.scenario.name}{strategies}: collision distances")
    ax.legend(loc="best", fontsize="small")
    ax.grid(True, lw=0.3, alpha=0.5)
    return ax
