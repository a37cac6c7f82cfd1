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

Everything but the Metrics record itself is one compiled function of the recorded
arrays, :func:`trajectory_metrics`, which the batched engine (:mod:`encircle.batch`)
calls on each trial's own buffers: both give the same numbers, bit for bit (sums in
numpy's order, :func:`~encircle.geometry.exact.numpy_sum`).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
from numba import njit

from .geometry._kernels import closest_point_polygon
from .geometry.exact import numpy_sum
from .geometry.obstacles import ObstacleSet, grid_candidates, nearest_obstacle_distance, pack_obstacles, unpack

__all__ = ["COLLISION_TOLERANCE", "LOSS_HYSTERESIS", "Metrics", "compute_metrics", "metrics_from", "trajectory_metrics"]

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


@njit(cache=True, error_model="numpy")
def _pursuer_clearance(traj, radii, tol):
    """(min ‖p_i − p_j‖ over t and i < j, count of (t, i < j) with d_ij < r_i + r_j − tol)."""
    T, n, _ = traj.shape
    best = math.inf
    hits = 0
    for t in range(T):
        for i in range(n):
            for j in range(i + 1, n):
                d = math.hypot(traj[t, i, 0] - traj[t, j, 0], traj[t, i, 1] - traj[t, j, 1])
                best = min(best, d)
                if d < (radii[i] + radii[j]) - tol:
                    hits += 1
    return best, hits


@njit(cache=True, error_model="numpy")
def _losses(d_e, eps):
    inside = False
    losses = 0
    for d in d_e:
        if not inside and d < 0:
            inside = True
        elif inside and d > eps:
            inside = False
            losses += 1
    return losses


@njit(cache=True, error_model="numpy")
def trajectory_metrics(pursuers, evader, encirclement_distance, radii, evader_radii, capture_radius, escape, obstacles):
    """The §7 numbers of a recorded trial, from its arrays alone.

    pursuers (T, n, 2), evader (T, 2), encirclement_distance (T,) d_e [m], T ≥ 1
    samples; radii (n,), evader_radii (1,) [m]; capture_radius r_c [m]; escape (4,) the
    escape window (±inf: none); obstacles ``ObstacleSet.packed``.

    Returns (d_mo, obstacle_hits, d_eo, d_mp, pursuer_hits, capture_sample,
    encirclement_sample, escaped, losses, final d_c, mean pursuer path, evader path):
    the samples are indices (−1: never); capture counts from sample 1.
    """
    T, n, _ = pursuers.shape
    d_mo, obstacle_hits = _obstacle_clearance(pursuers, radii, COLLISION_TOLERANCE, obstacles)
    d_eo, _ = _obstacle_clearance(evader.reshape((T, 1, 2)), evader_radii, COLLISION_TOLERANCE, obstacles)
    d_mp, pursuer_hits = _pursuer_clearance(pursuers, radii, COLLISION_TOLERANCE)
    capture = -1
    d_c = math.inf
    for t in range(T):
        d_c = math.inf
        for i in range(n):
            d_c = min(d_c, math.hypot(pursuers[t, i, 0] - evader[t, 0], pursuers[t, i, 1] - evader[t, 1]))
        if capture < 0 and t > 0 and d_c <= capture_radius:
            capture = t
    encircled = -1
    for t in range(T):
        if encirclement_distance[t] < 0:
            encircled = t
            break
    ex = evader[T - 1, 0]
    ey = evader[T - 1, 1]
    escaped = not (escape[0] <= ex <= escape[2] and escape[1] <= ey <= escape[3])
    path = np.zeros(n)
    for t in range(T - 1):
        for i in range(n):
            path[i] += math.hypot(pursuers[t + 1, i, 0] - pursuers[t, i, 0], pursuers[t + 1, i, 1] - pursuers[t, i, 1])
    steps = np.empty(max(T - 1, 0))
    for t in range(T - 1):
        steps[t] = math.hypot(evader[t + 1, 0] - evader[t, 0], evader[t + 1, 1] - evader[t, 1])
    evader_path = numpy_sum(steps, T - 1) if T > 1 else 0.0
    return (
        d_mo,
        obstacle_hits,
        d_eo,
        d_mp,
        pursuer_hits,
        capture,
        encircled,
        escaped,
        _losses(encirclement_distance, LOSS_HYSTERESIS),
        d_c,
        numpy_sum(path, n) / n,
        evader_path,
    )


def _finite(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


_NO_ESCAPE = np.array([-np.inf, -np.inf, np.inf, np.inf])


def compute_metrics(traj, obstacles: ObstacleSet | None = None, planner_ms_per_step: float = math.nan) -> Metrics:
    """Every §7 metric of a Trajectory, from its positions and scenario alone."""
    sc = traj.scenario
    obs = obstacles if obstacles is not None else pack_obstacles(sc.obstacles)
    numbers = trajectory_metrics(
        np.ascontiguousarray(traj.pursuers, dtype=np.float64),
        np.ascontiguousarray(traj.evader, dtype=np.float64),
        np.ascontiguousarray(traj.encirclement_distance, dtype=np.float64),
        np.ascontiguousarray(sc.pursuers.radii, dtype=np.float64),
        np.ascontiguousarray(sc.evader.radii, dtype=np.float64),
        float(sc.capture_radius),
        _NO_ESCAPE if sc.escape is None else sc.escape.as_array(),
        obs.packed,
    )
    return metrics_from(numbers, traj.t, sc.escape is not None, traj.steps, planner_ms_per_step)


def metrics_from(numbers: tuple, t: np.ndarray, has_escape: bool, steps: int, planner_ms_per_step: float) -> Metrics:
    """The Metrics of :func:`trajectory_metrics`' ``numbers``; ``t`` (T,) the sample times [s]."""
    d_mo, obstacle_hits, d_eo, d_mp, pursuer_hits, capture, encircled, escaped, losses, d_c, path, e_path = numbers
    t_c = float(t[capture]) if capture >= 0 else None
    escaped = bool(has_escape and escaped)
    captured = t_c is not None
    return Metrics(
        outcome="captured" if captured else "escaped" if escaped else "timeout",
        captured=captured,
        capture_time=t_c,
        encirclement_time=float(t[encircled]) if encircled >= 0 else None,
        escaped=escaped,
        timed_out=not captured and not escaped,
        steps=steps,
        min_obstacle_distance=_finite(d_mo),
        min_pursuer_distance=_finite(d_mp),
        evader_min_obstacle_distance=_finite(d_eo),
        collisions=int(obstacle_hits + pursuer_hits),
        obstacle_collisions=int(obstacle_hits),
        pursuer_collisions=int(pursuer_hits),
        encirclement_losses=int(losses),
        final_capture_distance=float(d_c),
        mean_path_length=float(path),
        evader_path_length=float(e_path),
        planner_ms_per_step=float(planner_ms_per_step),
    )
