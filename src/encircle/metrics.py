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

Several evaders (``Trajectory.evaders``), per evader k: its capture time, the first t > 0
with min_i ‖p_i − e_k‖ ≤ r_c before it first leaves the escape window (``escaped`` from
then); its encirclement time, the first t with d_e < 0 for the hull of the pursuers
assigned to it (``Trajectory.assignment``; all pursuers where none is recorded). The
team's: ``captured`` when every evader is, ``capture_time`` the time the last one is
(time to capture all), ``evaders_captured`` how many were, ``encirclement_time`` the time
every evader had been encircled once, ``encirclement_losses`` summed over the groups,
``evader_collisions`` evader–evader overlaps and evader–obstacle penetrations beyond
round-off, ``final_capture_distance`` the largest d_c over evaders still free at the end
(0 when none is), ``evader_path_length`` summed over evaders. These keys exist only then.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace

import numpy as np
from numba import njit

from .geometry._kernels import closest_point_polygon, encirclement_distance
from .geometry.exact import numpy_sum
from .geometry.obstacles import ObstacleSet, grid_candidates, nearest_obstacle_distance, pack_obstacles, unpack

__all__ = [
    "COLLISION_TOLERANCE",
    "LOSS_HYSTERESIS",
    "SEVERAL_METRICS",
    "Metrics",
    "compute_metrics",
    "metrics_from",
    "trajectory_metrics",
]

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
    #: Several evaders only (None, and absent from :meth:`to_dict`, with one): the number
    #: of evaders, how many were captured / escaped, each one's capture and encirclement
    #: time [s] (None: never), and the evaders' collisions.
    evaders: int | None = None
    evaders_captured: int | None = None
    evaders_escaped: int | None = None
    evader_capture_times: tuple[float | None, ...] | None = None
    evader_encirclement_times: tuple[float | None, ...] | None = None
    evader_collisions: int | None = None

    def to_dict(self) -> dict:
        d = asdict(self)
        if self.evaders is None:
            for k in SEVERAL_METRICS:
                del d[k]
        return d


#: The :class:`Metrics` fields of a game of several evaders.
SEVERAL_METRICS = (
    "evaders",
    "evaders_captured",
    "evaders_escaped",
    "evader_capture_times",
    "evader_encirclement_times",
    "evader_collisions",
)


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


def _first_time(t: np.ndarray, mask: np.ndarray) -> float | None:
    idx = np.flatnonzero(mask)
    return float(t[idx[0]]) if idx.size else None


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
    metrics = metrics_from(numbers, traj.t, sc.escape is not None, traj.steps, planner_ms_per_step)
    return metrics if traj.evaders is None else _several(traj, obs, metrics)


def metrics_from(numbers: tuple, t: np.ndarray, has_escape: bool, steps: int, planner_ms_per_step: float) -> Metrics:
    """The Metrics of :func:`trajectory_metrics`' ``numbers``; ``t`` (T,) the sample times [s]."""
    d_mo, obstacle_hits, d_eo, d_mp, pursuer_hits, capture, encircled, escaped, losses, d_c, path, e_path = numbers
    t_c = float(t[capture]) if capture >= 0 else None
    captured = t_c is not None
    # One outcome per trial: a capture on the sample the evader leaves the window counts
    # as a capture (the loop's event order), so escaped excludes it.
    escaped = bool(has_escape and escaped) and not captured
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
def _several(traj, obs: ObstacleSet, base: Metrics) -> Metrics:
    """``base`` (evader 0's metrics) with the team's and each evader's of a game of
    several evaders (the module docstring)."""
    sc = traj.scenario
    P = np.ascontiguousarray(traj.pursuers)
    E = np.ascontiguousarray(traj.evaders)  # (T, m, 2)
    T, m, _ = E.shape
    window = sc.escape.as_array() if sc.escape is not None else None
    d_c = np.hypot(*(P[:, :, None, :] - E[:, None, :, :]).transpose(3, 0, 1, 2)).min(axis=1)  # (T, m)
    assignment = traj.assignment
    capture, encircle, out_at = [], [], []
    losses = 0
    for k in range(m):
        caught = d_c[:, k] <= sc.capture_radius
        caught[0] = False
        outside = np.zeros(T, dtype=bool) if window is None else ~_inside_all(window, E[:, k])
        c = int(np.argmax(caught)) if caught.any() else T
        o = int(np.argmax(outside)) if outside.any() else T
        t_c = float(traj.t[c]) if c < T and c <= o else None
        end = min(c, o, T - 1)  # the evader is in the game at samples 0..end
        capture.append(t_c)
        out_at.append("captured" if t_c is not None else "escaped" if o < T else "free")
        d_e = np.empty(end + 1)
        for t in range(end + 1):
            recorded = assignment is not None and bool((assignment[t] >= 0).any())
            members = assignment[t] == k if recorded else np.ones(P.shape[1], dtype=bool)
            if members.any():
                d_e[t] = encirclement_distance(np.ascontiguousarray(P[t][members]), E[t, k, 0], E[t, k, 1])
            else:
                d_e[t] = math.inf  # no pursuer on it: not encircled
        encircle.append(_first_time(traj.t[: end + 1], d_e < 0))
        losses += _losses(d_e, LOSS_HYSTERESIS)
    captured = all(t is not None for t in capture)
    escaped = "escaped" in out_at
    d_eo, eo_hits = _obstacle_clearance(E, sc.evader.radii.copy(), COLLISION_TOLERANCE, obs.packed)
    _, ee_hits = _pursuer_clearance(E, np.ascontiguousarray(sc.evader.radii, dtype=np.float64), COLLISION_TOLERANCE)
    free_final = [d_c[-1, k] for k in range(m) if out_at[k] == "free"]
    return replace(
        base,
        outcome="captured" if captured else "escaped" if escaped else "timeout",
        captured=captured,
        capture_time=max(capture) if captured else None,  # type: ignore[type-var]
        encirclement_time=max(encircle) if all(t is not None for t in encircle) else None,  # type: ignore[type-var]
        escaped=escaped and not captured,
        timed_out=not captured and not escaped,
        evader_min_obstacle_distance=_finite(d_eo),
        encirclement_losses=losses,
        final_capture_distance=float(max(free_final)) if free_final else 0.0,
        evader_path_length=float(np.hypot(*np.diff(E, axis=0).transpose(2, 0, 1)).sum()) if traj.steps else 0.0,
        evaders=m,
        evaders_captured=sum(t is not None for t in capture),
        evaders_escaped=out_at.count("escaped"),
        evader_capture_times=tuple(capture),
        evader_encirclement_times=tuple(encircle),
        evader_collisions=int(eo_hits + ee_hits),
    )


def _inside_all(box: np.ndarray, p: np.ndarray) -> np.ndarray:
    """(T,) whether each point of ``p`` (T, 2) is inside ``box``."""
    return (box[0] <= p[:, 0]) & (p[:, 0] <= box[2]) & (box[1] <= p[:, 1]) & (p[:, 1] <= box[3])


def _inside(box: np.ndarray, p: np.ndarray) -> bool:
    return bool(box[0] <= p[0] <= box[2] and box[1] <= p[1] <= box[3])
