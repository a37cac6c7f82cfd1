"""Make a pursuit law safe: project each desired step into the safe set S_i (ALGORITHM.md §2).

Laws without their own collision avoidance (``sh``, ``am``, ``greedy``) say where each
pursuer would like to be after one step. :func:`safe_steps_kernel` builds, per pursuer,

    S_i ∩ R_i,   R_i = [p_i − v_max τ, p_i + v_max τ]²  (the reachable box),

with S_i the buffered separating lines with the other pursuers (a·(p − p_i) ≤
(‖p_j − p_i‖ − r_i − r_j)/2, i.e. a·p ≤ a·(p_i + p_j)/2 − r_i for equal radii),
the unbuffered evader bisector and the obstacle half-planes buffered by r_i, every normal
a unit vector (``cells._site_polygon``), and moves the desired point to its nearest point
of that polygon; τ is the look-ahead, one step Δt by default. The polygon is convex and
contains p_i (collision-free state), so the clamped step p_i → goal stays in S_i: the
same guarantee as OA-ECBVC. R_i only keeps the polygon small (cheap clipping, few
obstacles); it never binds a motion of length ≤ v_max τ.

:class:`ProjectedPursuer` is the base of such laws: subclasses implement
:meth:`ProjectedPursuer.desired`; ``safe=False`` (``encircle compare --unsafe``) skips
the projection and runs the law raw, so its collisions show in the metrics.
"""

from __future__ import annotations

import math
from typing import ClassVar

import numpy as np
from numba import njit

from ..cells import _site_polygon, clip_workspace, max_vertices, pursuer_neighbours, robot_neighbours, store_polygon
from ..core import Observation, Plan, observe
from ..geometry._kernels import ZERO, closest_point_polygon
from ..geometry.obstacles import obstacle_count
from ..world.scene import Scene
from .assignment import Groups
from .base import Strategy
from .catalogue import ProjectedParams

__all__ = ["ProjectedPursuer", "safe_steps_kernel", "safe_steps_multi_kernel", "step_toward", "step_toward_into"]


@njit(cache=True, error_model="numpy")
def safe_steps_kernel(pursuers, radii, evader, reach, desired, obstacles):
    """Every pursuer's S_i ∩ R_i and its desired point projected into it.

    Parameters
    ----------
    pursuers : (n, 2) [m]; radii : (n,) r_i [m]; evader : (2,) [m];
    reach : half-size of the reachable box R_i, v_max·τ [m];
    desired : (n, 2) points the law wants to reach [m];
    obstacles : ``ObstacleSet.packed``.

    Returns
    -------
    polygons : (n, 2, K) absolute x, y of S_i ∩ R_i (CCW), K = ``cells.max_vertices(n, m)``;
    counts : (n,) int64 vertex
    counts; goals : (n, 2) the nearest point of the polygon to ``desired`` (itself when
    inside; p_i when the polygon is empty, which a collision-free state never gives).
    """
    n = pursuers.shape[0]
    nbr, nbr_radius = pursuer_neighbours(pursuers, radii, evader)
    return _safe_steps(
        pursuers, radii, nbr, nbr_radius, max_vertices(n, obstacle_count(obstacles)), reach, desired, obstacles
    )


@njit(cache=True, error_model="numpy")
def safe_steps_multi_kernel(pursuers, radii, evaders, evader_radii, free, reach, desired, obstacles):
    """:func:`safe_steps_kernel` in a game of several evaders: S_i is cut by every pursuer
    and every evader (``cells.robot_neighbours``: unbuffered bisectors with the evaders
    in the game, buffered lines with the held discs ``evader_radii`` of those out of it).
    evaders : (m, 2) [m]; evader_radii : (m,) [m]; free : (m,) bool. K =
    ``cells.max_vertices(n + m − 1, m_obstacles)``."""
    n = pursuers.shape[0]
    nbr, nbr_radius = robot_neighbours(pursuers, radii, evaders, evader_radii, free)
    K = max_vertices(n + evaders.shape[0] - 1, obstacle_count(obstacles))
    return _safe_steps(pursuers, radii, nbr, nbr_radius, K, reach, desired, obstacles)


@njit(cache=True, error_model="numpy")
def _safe_steps(pursuers, radii, nbr, nbr_radius, K, reach, desired, obstacles):
    """The loop of :func:`safe_steps_kernel` over the pursuers, cut by the robots ``nbr``."""
    n = pursuers.shape[0]
    polygons = np.zeros((n, 2, K))
    counts = np.zeros(n, dtype=np.int64)
    goals = np.empty((n, 2))
    seen, cand, W, cell = clip_workspace(K, obstacles)
    bb = np.empty(4)
    for i in range(n):
        sx = pursuers[i, 0]
        sy = pursuers[i, 1]
        bb[0] = sx - reach
        bb[1] = sy - reach
        bb[2] = sx + reach
        bb[3] = sy + reach
        k = _site_polygon(sx, sy, radii[i], nbr, nbr_radius, i, bb, radii[i], obstacles, seen, cand, W, cell)
        counts[i] = k
        store_polygon(polygons[i], ZERO, cell, k, sx, sy)
        if k == 0:
            goals[i, 0] = sx
            goals[i, 1] = sy
            continue
        qx, qy, d = closest_point_polygon(cell[0], cell[1], ZERO, k, desired[i, 0] - sx, desired[i, 1] - sy)
        if d > 0.0:
            goals[i, 0] = sx + qx
            goals[i, 1] = sy + qy
        else:
            goals[i, 0] = desired[i, 0]
            goals[i, 1] = desired[i, 1]
    return polygons, counts, goals


def step_toward(positions: np.ndarray, targets: np.ndarray, reach: float) -> np.ndarray:
    """(n, 2): each position moved toward its target by at most ``reach`` [m] (full
    speed unless the target is nearer). Positions equal to their target stay put.
    ``targets`` is (n, 2), or (1, 2) for one target shared by all (:func:`step_toward_into`)."""
    positions = np.ascontiguousarray(positions, dtype=np.float64)
    out = np.empty_like(positions)
    step_toward_into(positions, np.ascontiguousarray(targets, dtype=np.float64), float(reach), out)
    return out


@njit(cache=True, error_model="numpy")
def step_toward_into(positions, targets, reach, out):
    """:func:`step_toward` written into ``out`` (n, 2); ``targets`` (n, 2) or (1, 2)."""
    shared = targets.shape[0] == 1
    for i in range(positions.shape[0]):
        t = 0 if shared else i
        dx = targets[t, 0] - positions[i, 0]
        dy = targets[t, 1] - positions[i, 1]
        norm = math.hypot(dx, dy)
        scale = reach / norm if norm > reach else 1.0
        out[i, 0] = positions[i, 0] + dx * scale
        out[i, 1] = positions[i, 1] + dy * scale


def _box_polygons(positions: np.ndarray, reach: float, K: int) -> tuple[np.ndarray, np.ndarray]:
    """The reachable boxes R_i as (n, 2, K) CCW polygons: the raw laws' 'safe' polygons."""
    n = positions.shape[0]
    out = np.zeros((n, 2, K))
    corners = np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]]) * reach
    for c in range(4):
        out[:, 0, c] = positions[:, 0] + corners[c, 0]
        out[:, 1, c] = positions[:, 1] + corners[c, 1]
    return out, np.full(n, 4, dtype=np.int64)


class ProjectedPursuer(Strategy):
    """A pursuit law made safe by projecting its desired step into S_i ∩ R_i.

    Subclasses implement :meth:`desired` and may extend ``Params`` (subclass
    ``ProjectedPursuer.Params`` to keep ``safe``).
    """

    side = "pursuer"
    #: The look-ahead [s] by robot model when ``lookahead`` is None, tuned per law on the
    #: tuning seeds 1000–1049 (docs/strongest.md, ``benchmarks/strongest_tuning.py``); a
    #: model not listed (the single integrator) looks one step Δt ahead.
    LOOKAHEAD: ClassVar[dict[str, float]] = {"triple": 1.0, "unicycle": 0.5}

    Params = ProjectedParams  # safe, lookahead and the chase of ChaseParams

    def reset(self, scene: Scene, rng: np.random.Generator) -> None:
        super().reset(scene, rng)
        sc = scene.scenario
        self._radii = np.ascontiguousarray(sc.pursuers.radii, dtype=np.float64)
        #: The look-ahead [s] and the distance v_max · look-ahead [m] the law moves in it.
        self._horizon = float(self.params.lookahead or self.LOOKAHEAD.get(sc.dynamics, sc.dt))
        self._reach = float(sc.pursuers.max_speed * self._horizon)
        self._obstacles = scene.packed
        self._K = scene.max_vertices
        #: Several evaders: (n,) the evader each pursuer went for in the last
        #: :meth:`desired_several`, else None.
        self.assignment: np.ndarray | None = None
        self._groups = Groups(self.mind, self.params.assigner())

    def know(self, radii, obstacles, members, evaders) -> None:
        super().know(radii, obstacles, members, evaders)
        self._groups.know(members, evaders, self.params.assigner())

    def desired(self, obs: Observation) -> np.ndarray:
        """(n, 2) where each pursuer would like to be one look-ahead from now, within
        ``self._reach`` = v_max · look-ahead of its position (one step Δt by default),
        chasing ``obs.evader`` (one evader)."""
        raise NotImplementedError  # pragma: no cover

    def desired_several(self, obs: Observation) -> np.ndarray:
        """:meth:`desired` in a game of several evaders: each pursuer is given its evader
        by the assignment rule (``assignment``, :class:`~encircle.strategies.assignment.Groups`),
        and each group's own mind runs :meth:`desired` on the Observation of its pursuers
        and its evader. Sets :attr:`assignment`."""
        assert obs.evaders is not None and obs.free is not None
        targets, groups = self._groups.split(obs.pursuers, obs.evaders, obs.free)
        want = np.empty_like(obs.pursuers)
        for k, members, mind in groups:
            mind._radii = np.ascontiguousarray(self._radii[members])
            mind._obstacles = self._obstacles
            want[members] = mind.desired(observe(obs.t, obs.step, obs.pursuers[members], obs.evaders[k]))
        self.assignment = targets
        return want

    def plan(self, obs: Observation) -> Plan:
        want = self.desired_several(obs) if obs.several else self.desired(obs)
        want = np.ascontiguousarray(want, dtype=np.float64)
        # Several evaders: the evader each pursuer's law went for this step, if it says.
        extra = {"assignment": self.assignment} if obs.several and self.assignment is not None else {}
        if not self.params.safe:
            safe, k = _box_polygons(obs.pursuers, self._reach * (1.0 + 1e-9), self._K)
            return Plan(want, safe, k, info={"projected": np.zeros(len(want), dtype=bool)} | extra)
        if obs.several:
            assert obs.evaders is not None and obs.free is not None and obs.evader_radii is not None
            polygons, counts, goals = safe_steps_multi_kernel(
                obs.pursuers, self._radii, obs.evaders, obs.evader_radii, obs.free, self._reach, want, self._obstacles
            )
        else:
            polygons, counts, goals = safe_steps_kernel(
                obs.pursuers, self._radii, obs.evader, self._reach, want, self._obstacles
            )
        moved = np.hypot(*(goals - want).T) > 1e-12 * max(1.0, math.hypot(*obs.evader))
        return Plan(goals, polygons, counts, info={"projected": moved} | extra)
