"""Metrics of a trial (paper §II, §VI; ALGORITHM.md §7): pure functions of a Trajectory.

They read only the recorded positions and the scenario, never the planner's own
bookkeeping, so anyone can recheck a saved run.

=================================  ========================================================
``capture_time`` t_c               first t > 0 with d_c = min_i ‖p_i − p_e‖ ≤ r_c (Eq. 2)
``encirclement_time`` t_e          first t with d_e < 0 (Eq. 1)
``min_obstacle_distance`` d_mo     min over t, i of the centre-to-obstacle distance (Eq. 3)
``min_pursuer_distance`` d_mp      min over t, i ≠ j of ‖p_i − p_j‖ (Eq. 4)
``collisions``                     (t, pair) events with clearance below −1e-9 m:
                                   d_io < r_i or d_ij < r_i + r_j beyond round-off
``encirclement_losses``            times d_e rose above +ε after being < 0 (ε = 0.05 m)
=================================  ========================================================
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
from numba import njit

from .geometry._kernels import closest_point_polygon
from .geometry.obstacles import ObstacleSet, grid_candidates, nearest_obstacle_distance, pack_obstacles, unpack

__all__ = ["COLLISION_TOLERANCE", "LOSS_HYSTERESIS", "Metrics", "compute_metrics"]

#: Penetration [m] tolerated as round-off before a contact counts as a collision.
COLLISION_TOLERANCE = 1e-9
#: ε [m]: the evader must be this far outside the hull for encirclement to count as lost.
LOSS_HYSTERESIS = 0.05


@dataclass(frozen=True)
class Metrics:
    """Per-trial results. Distances in m, times in s; None where undefined."""

    outcome: str
    captured: bool
    capture_time: float | None
    encirclement_time: float | None
    escaped: bool
    timed_out: bool
    steps: int
    min_obstacle_distance: float | None
    min_pursuer_distance: float | None
    evader_min_obstacle_distance: float | None
    collisions: int
    obstacle_collisions: int
    pursuer_collisions: int
    encirclement_losses: int
    final_capture_distance: float
    mean_path_length: float
    evader_path_length: float
    planner_ms_per_step: float
    #: Receding-horizon solver statistics (None for the single integrator): median and 95th
    #: percentile of the QP solver's own time per robot per step [ms] (DAQP by default,
    #: OSQP with ``mpc.solver: osqp``; triple integrator only), and fallbacks to the
    #: braking plan (0 for the unicycle).
    solve_ms_median: float | None = None
    solve_ms_p95: float | None = None
    fallbacks: int | None = None

    def to_dict(self) -> dict:
        return asdict(self)


@njit(cache=True, error_model="numpy")
def _obstacle_clearance(traj, radii, tol, obstacles):
    """(min centre-to-obstacle distance, count of (t, i, o) with d_io < r_i − tol).

    traj : (T, n, 2) [m]; radii : (n,) [m]; tol [m]; obstacles : ``ObstacleSet.packed``.
    """
    vx, vy, _, _, _, meta, offsets, start, items = unpack(obstacles)
    T, n, _ = traj.shape
    m = offsets.shape[0] - 1
    seen = np.zeros(max(m, 1), dtype=np.bool_)
    cand = np.empty(max(m, 1), dtype=np.int64)
    best = math.inf
    hits = 0
    for t in range(T):
        for i in range(n):
            px = traj[t, i, 0]
            py = traj[t, i, 1]
            d = nearest_obstacle_distance(obstacles, px, py)
            best = min(best, d)
            if d < radii[i] - tol:
                c = grid_candidates(meta, start, items, px, py, radii[i], seen, cand)
                for s in range(c):
                    o = cand[s]
                    _, _, dd = closest_point_polygon(vx, vy, offsets[o], offsets[o + 1], px, py)
                    if dd < radii[i] - tol:
                        hits += 1
    return best, hits


def _pursuer_clearance(traj: np.ndarray, radii: np.ndarray) -> tuple[float, int]:
    n = traj.shape[1]
    if n < 2:
        return math.inf, 0
    iu, ju = np.triu_indices(n, 1)
    d = np.hypot(*(traj[:, iu] - traj[:, ju]).transpose(2, 0, 1))
    hits = int(np.count_nonzero(d < (radii[iu] + radii[ju]) - COLLISION_TOLERANCE))
    return float(d.min()), hits


def _first_time(t: np.ndarray, mask: np.ndarray) -> float | None:
    idx = np.flatnonzero(mask)
    return float(t[idx[0]]) if idx.size else None


def _losses(d_e: np.ndarray, eps: float) -> int:
    inside, losses = False, 0
    for d in d_e:
        if not inside and d < 0:
            inside = True
        elif inside and d > eps:
            inside = False
            losses += 1
    return losses


def _finite(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


def compute_metrics(traj, obstacles: ObstacleSet | None = None, planner_ms_per_step: float = math.nan) -> Metrics:
    """Every §7 metric of a Trajectory, from its positions and scenario alone."""
    sc = traj.scenario
    obs = obstacles if obstacles is not None else pack_obstacles(sc.obstacles)
    P = np.ascontiguousarray(traj.pursuers)
    E = np.ascontiguousarray(traj.evader)
    radii = np.ascontiguousarray(sc.pursuers.radii)
    d_mo, obstacle_hits = _obstacle_clearance(P, radii, COLLISION_TOLERANCE, obs.packed)
    d_eo, _ = _obstacle_clearance(E[:, None, :].copy(), sc.evader.radii.copy(), COLLISION_TOLERANCE, obs.packed)
    d_mp, pursuer_hits = _pursuer_clearance(P, sc.pursuers.radii)
    d_c = np.hypot(*(P - E[:, None, :]).transpose(2, 0, 1)).min(axis=1)
    capture_mask = d_c <= sc.capture_radius
    capture_mask[0] = False
    t_c = _first_time(traj.t, capture_mask)
    escaped = bool(sc.escape is not None and not _inside(sc.escape.as_array(), E[-1]))
    captured = t_c is not None
    timed_out = not captured and not escaped
    d_e = traj.encirclement_distance
    steps_len = np.hypot(*np.diff(P, axis=0).transpose(2, 0, 1)).sum(axis=0) if traj.steps else np.zeros(P.shape[1])
    return Metrics(
        outcome="captured" if captured else "escaped" if escaped else "timeout",
        captured=captured,
        capture_time=t_c,
        encirclement_time=_first_time(traj.t, d_e < 0),
        escaped=escaped,
        timed_out=timed_out,
        steps=traj.steps,
        min_obstacle_distance=_finite(d_mo),
        min_pursuer_distance=_finite(d_mp),
        evader_min_obstacle_distance=_finite(d_eo),
        collisions=int(obstacle_hits + pursuer_hits),
        obstacle_collisions=int(obstacle_hits),
        pursuer_collisions=int(pursuer_hits),
        encirclement_losses=_losses(d_e, LOSS_HYSTERESIS),
        final_capture_distance=float(d_c[-1]),
        mean_path_length=float(steps_len.mean()),
        evader_path_length=float(np.hypot(*np.diff(E, axis=0).T).sum()) if traj.steps else 0.0,
        planner_ms_per_step=float(planner_ms_per_step),
    )


def _inside(box: np.ndarray, p: np.ndarray) -> bool:
    return bool(box[0] <= p[0] <= box[2] and box[1] <= p[1] <= box[3])
