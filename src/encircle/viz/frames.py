"""What every frame of a replay shows, recomputed from a recorded trajectory.

The cells drawn are the OA-ECBVC cells of the recorded positions, recomputed with the
kernels the ``oa-ecbvc`` strategy plans with — so for that strategy a figure, an
animation or the HTML replay shows exactly the cells it used at each sample. Other
pursuer strategies (``sh``, ``greedy``, ``oavc``, ``am``) plan in regions of their own;
their figures show the OA-ECBVC cells of their positions, for comparison, not their own:

==========================  ============================================================
pursuers' OA-ECBVCs V_i     ``cells.pursuer_cells_kernel`` with the recorded box E
                            (``traj.box[k]``), or Eq. (8) (``cells.eq8_half``) when the
                            strategy recorded none (Eq. 12)
evader's cell               ``cells.evader_cell_kernel`` bounded by the world box (Eq. 20)
d_mo, d_mp                  Eqs. (3)–(4) per sample (``nearest_obstacle_distance``)
several evaders             ``cells.pursuer_cells_multi_kernel`` with the recorded
                            assignment and group boxes (Eq. 8 over each group where none
                            was recorded), ``cells.evader_cells_multi_kernel``
==========================  ============================================================

Pure numpy on top of the kernels: no matplotlib here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..cells import (
    eq8_half,
    evader_cell_kernel,
    evader_cells_multi_kernel,
    max_vertices,
    pursuer_cells_kernel,
    pursuer_cells_multi_kernel,
)
from ..geometry.obstacles import nearest_obstacle_distance, pack_obstacles

__all__ = [
    "PHASE_NAMES",
    "Clearances",
    "FrameCells",
    "capture_index",
    "clearances",
    "frame_boxes",
    "frame_cells",
    "held_radii",
    "load_with_extras",
    "optional_array",
    "phase_labels",
    "speeds",
]

_KNOWN = {"t", "pursuers", "evader", "encirclement_distance", "phase", "box", "scenario", "meta"}

#: ``traj.phase`` codes of the oa-ecbvc strategy.
PHASE_NAMES = {0: "encircling", 1: "capturing"}


def optional_array(traj, *names: str) -> np.ndarray | None:
    """The first of ``names`` that the trajectory carries (an attribute or a ``meta``
    entry), as an array, else None. Dynamics other than the single integrator may
    record velocities or headings; nothing here requires them."""
    for name in names:
        value = getattr(traj, name, None)
        if value is None and isinstance(getattr(traj, "meta", None), dict):
            value = traj.meta.get(name)
        if value is not None:
            return np.asarray(value, dtype=np.float64)
    return None


def load_with_extras(path):
    """:func:`encircle.load_trajectory`, plus any further numeric per-sample arrays of
    the file (velocities, headings of other dynamics) in ``meta``, where
    :func:`optional_array` finds them."""
    import dataclasses

    from ..sim.trajectory import read_npz, trajectory_from_arrays

    data = read_npz(path)
    traj = trajectory_from_arrays(data, path)
    T = traj.t.shape[0]
    extras = {
        k: v
        for k, v in data.items()
        if k not in _KNOWN
        and not k.startswith("cell_")
        and getattr(traj, k, None) is None  # not already read by load_trajectory
        and v.dtype.kind in "fiu"
        and v.ndim >= 1
        and v.shape[0] == T
    }
    return dataclasses.replace(traj, meta=dict(traj.meta) | extras) if extras else traj


def frame_boxes(traj) -> tuple[np.ndarray, np.ndarray]:
    """The box E of every sample, (T, 4) ``[x_lo, y_lo, x_hi, y_hi]`` [m], and a (T,)
    bool that is True where it came from Eq. (8) because none was recorded.

    The last sample has no plan of its own (the trial ended there); it keeps the box
    of the sample before when that one was recorded.
    """
    T = traj.t.shape[0]
    boxes = np.array(traj.box, dtype=np.float64, copy=True).reshape(T, 4)
    recorded = np.all(np.isfinite(boxes), axis=1)
    if T > 1 and not recorded[-1] and recorded[-2]:
        boxes[-1] = boxes[-2]
        recorded[-1] = True
    from_eq8 = ~recorded
    for k in np.flatnonzero(from_eq8):
        e = traj.evader[k]
        P = np.ascontiguousarray(traj.pursuers[k], dtype=np.float64)
        hx, hy = eq8_half(P, np.ascontiguousarray(e, dtype=np.float64))
        boxes[k] = (e[0] - hx, e[1] - hy, e[0] + hx, e[1] + hy)
    return boxes, from_eq8


@dataclass(frozen=True, eq=False)
class FrameCells:
    """The n + 1 cells of every sample: pursuers' V_i in order, the evader's last.

    vertices : (T, n + 1, 2, K) [m], x in row 0, y in row 1, CCW; counts : (T, n + 1)
    int, vertex counts (0 for an empty cell); boxes : (T, 4) E; from_eq8 : (T,) bool.
    With m evaders: n + m cells, the evaders' last; group_boxes : (T, m, 4) each
    evader's E (NaN while no pursuer chases it), ``boxes`` evader 0's; assignment :
    (T, n) int, the evader each pursuer's cell was computed for (the recorded one, else
    the nearest evader in the game).
    """

    vertices: np.ndarray
    counts: np.ndarray
    boxes: np.ndarray
    from_eq8: np.ndarray
    group_boxes: np.ndarray | None = None
    assignment: np.ndarray | None = None

    def polygon(self, k: int, i: int) -> np.ndarray:
        """Cell i (pursuers 0..n−1, the evader n) at sample k, (m, 2)."""
        return self.vertices[k, i, :, : self.counts[k, i]].T

    def polygons(self, k: int) -> list[np.ndarray]:
        """The n + 1 cells at sample k, each (m, 2)."""
        return [self.polygon(k, i) for i in range(self.counts.shape[1])]


def frame_cells(traj) -> FrameCells:
    """Recompute every sample's cells with the planner's kernels (module docstring)."""
    if traj.evaders is not None:
        return _frame_cells_several(traj)
    sc = traj.scenario
    obstacles = pack_obstacles(sc.obstacles)
    P_all = np.ascontiguousarray(traj.pursuers, dtype=np.float64)
    E_all = np.ascontiguousarray(traj.evader, dtype=np.float64)
    T, n, _ = P_all.shape
    K = max_vertices(n, obstacles.count)
    radii = np.ascontiguousarray(sc.pursuers.radii, dtype=np.float64)
    r_e = float(sc.evader.radii[0])
    world = sc.world.as_array().astype(np.float64)
    boxes, from_eq8 = frame_boxes(traj)
    vertices = np.zeros((T, n + 1, 2, K))
    counts = np.zeros((T, n + 1), dtype=np.int64)
    for k in range(T):
        polygons, _, c = pursuer_cells_kernel(P_all[k], radii, E_all[k], boxes[k], obstacles.packed)
        vertices[k, :n] = polygons[:, 2:4]
        counts[k, :n] = c[:, 1]
        m, _, _, _ = evader_cell_kernel(P_all[k], E_all[k], r_e, world, obstacles.packed, vertices[k, n])
        counts[k, n] = m
    return FrameCells(vertices, counts, boxes, from_eq8)


def held_radii(traj) -> np.ndarray:
    """(T, m) the disc each evader is kept clear by at every sample: its radius in the
    game, from the sample it leaves on the disc it holds (:func:`encircle.sim.outcomes.held_radius`)."""
    from ..sim.outcomes import held_radius

    sc = traj.scenario
    status = np.asarray(traj.evader_status)
    out = np.tile(np.asarray(sc.evader.radii, dtype=np.float64), (status.shape[0], 1))
    for k in range(status.shape[1]):
        left = np.flatnonzero(status[:, k] != 0)
        if left.size:
            c = left[0]
            out[c:, k] = held_radius(traj.pursuers[c], sc.pursuers.radii, traj.evaders[c, k], float(sc.evader.radii[k]))
    return out


def _frame_cells_several(traj) -> FrameCells:
    """:func:`frame_cells` of a game of several evaders (module docstring)."""
    sc = traj.scenario
    obstacles = pack_obstacles(sc.obstacles)
    P_all = np.ascontiguousarray(traj.pursuers, dtype=np.float64)
    E_all = np.ascontiguousarray(traj.evaders, dtype=np.float64)
    T, n, _ = P_all.shape
    m = E_all.shape[1]
    K = max_vertices(n + m - 1, obstacles.count)
    radii = np.ascontiguousarray(sc.pursuers.radii, dtype=np.float64)
    r_e = np.ascontiguousarray(sc.evader.radii, dtype=np.float64)
    held = held_radii(traj)
    world = sc.world.as_array().astype(np.float64)
    assignment = np.array(traj.assignment, dtype=np.int64)
    group_boxes = np.array(traj.group_box, dtype=np.float64)
    if T > 1:  # the last sample has no plan: it keeps the one before
        assignment[-1], group_boxes[-1] = assignment[-2], group_boxes[-2]
    vertices = np.zeros((T, n + m, 2, K))
    counts = np.zeros((T, n + m), dtype=np.int64)
    from_eq8 = np.zeros(T, dtype=bool)
    chased = np.zeros((T, n), dtype=np.int64)
    for k in range(T):
        free = np.asarray(traj.evader_status[k]) == 0
        targets = assignment[k]
        if (targets < 0).any() or not free[targets].all():  # none recorded: the nearest evader in the game
            d = np.hypot(*(P_all[k][:, None] - E_all[k][None]).transpose(2, 0, 1))
            targets = np.argmin(np.where(free[None, :] | ~free.any(), d, np.inf), axis=1)
        chased[k] = targets
        for g in np.unique(targets):
            if not np.all(np.isfinite(group_boxes[k, g])):
                hx, hy = eq8_half(np.ascontiguousarray(P_all[k][targets == g]), E_all[k, g])
                e = E_all[k, g]
                group_boxes[k, g] = (e[0] - hx, e[1] - hy, e[0] + hx, e[1] + hy)
                from_eq8[k] = True
        boxes = np.ascontiguousarray(np.nan_to_num(group_boxes[k]))
        polygons, _, c = pursuer_cells_multi_kernel(
            P_all[k], radii, E_all[k], held[k], free, targets, boxes, obstacles.packed
        )
        vertices[k, :n] = polygons[:, 2:4]
        counts[k, :n] = c[:, 1]
        ev, ec, _ = evader_cells_multi_kernel(P_all[k], E_all[k], r_e, held[k], free, world, obstacles.packed, K)
        vertices[k, n:] = ev
        counts[k, n:] = ec
    return FrameCells(vertices, counts, group_boxes[:, 0].copy(), from_eq8, group_boxes, chased)


@dataclass(frozen=True, eq=False)
class Clearances:
    """Per-sample distances [m] (paper Eqs. 3–4, Fig. 4a).

    obstacle : (T, n + 1) centre-to-nearest-obstacle distance of each robot (pursuers,
    then the evader; +inf without obstacles); pursuer : (T, n + 1) distance to the
    nearest *other* pursuer (for the evader: the nearest pursuer, d_c); evader : (T, n)
    each pursuer's distance to the evader. d_mo(t) = obstacle[:, :n].min(1) and
    d_mp(t) = pursuer[:, :n].min(1).
    """

    obstacle: np.ndarray
    pursuer: np.ndarray
    evader: np.ndarray

    @property
    def d_mo(self) -> np.ndarray:
        return self.obstacle[:, :-1].min(axis=1)

    @property
    def d_mp(self) -> np.ndarray:
        return self.pursuer[:, :-1].min(axis=1)


def clearances(traj) -> Clearances:
    """Distances of every robot at every sample (see :class:`Clearances`)."""
    packed = pack_obstacles(traj.scenario.obstacles).packed
    P = np.asarray(traj.pursuers, dtype=np.float64)
    E = np.asarray(traj.evader, dtype=np.float64)
    T, n, _ = P.shape
    robots = np.concatenate([P, E[:, None, :]], axis=1)
    obstacle = np.empty((T, n + 1))
    for k in range(T):
        for i in range(n + 1):
            obstacle[k, i] = nearest_obstacle_distance(packed, robots[k, i, 0], robots[k, i, 1])
    gap = np.hypot(*(robots[:, :, None, :] - P[:, None, :, :]).transpose(3, 0, 1, 2))  # (T, n+1, n)
    idx = np.arange(n)
    gap[:, idx, idx] = math.inf
    return Clearances(obstacle, gap.min(axis=2) if n else np.full((T, n + 1), math.inf), gap[:, n, :])


def speeds(traj) -> np.ndarray:
    """Speed [m/s] of every robot at every sample, (T, n + 1), the evader last.

    Recorded velocities are used when the trajectory has them (``pursuer_velocities``
    / ``evader_velocities``); otherwise the step taken from each sample, (p_{k+1} − p_k)/Δt
    (the last sample repeats the one before).
    """
    dt = traj.scenario.dt
    P = np.asarray(traj.pursuers, dtype=np.float64)
    E = np.asarray(traj.evader, dtype=np.float64)
    robots = np.concatenate([P, E[:, None, :]], axis=1)
    T = robots.shape[0]
    out = np.zeros(robots.shape[:2])
    if T > 1:
        step = np.hypot(*np.diff(robots, axis=0).transpose(2, 0, 1)) / dt
        out[:-1] = step
        out[-1] = step[-1]
    vp = optional_array(traj, "pursuer_velocities", "velocities")
    if vp is not None and vp.shape == P.shape:
        out[:, :-1] = np.hypot(vp[..., 0], vp[..., 1])
    ve = optional_array(traj, "evader_velocities")
    if ve is not None and ve.reshape(-1, 2).shape == E.shape:
        ve = ve.reshape(-1, 2)
        out[:, -1] = np.hypot(ve[:, 0], ve[:, 1])
    return out


def capture_index(traj, metrics=None) -> int | None:
    """The sample of capture (from ``compute_metrics``), or None."""
    if metrics is None:
        from ..metrics import compute_metrics

        metrics = compute_metrics(traj)
    if not metrics.captured or metrics.capture_time is None:
        return None
    return int(np.searchsorted(traj.t, metrics.capture_time - 1e-9))


def phase_labels(traj, capture_k: int | None = None) -> list[str]:
    """ "encircling" / "capturing" / "captured" (from ``capture_k`` on) for each
    sample; "" where the strategy reports no phase. The last sample, which has no
    plan, repeats the phase of the one before."""
    phase = np.asarray(traj.phase).astype(int)
    labels = [PHASE_NAMES.get(int(p), "") for p in phase]
    if len(labels) > 1 and labels[-1] == "":
        labels[-1] = labels[-2]
    if capture_k is not None:
        for k in range(capture_k, len(labels)):
            labels[k] = "captured"
    return labels
