"""What each robot knows this step under limited sensing (the scenario's ``sensing`` key).

Each step, from the true positions (docs/sensing.md):

1. **sensing**: robot a senses robot b when ‖p_a − p_b‖ ≤ R_s, and obstacle O when the
   distance from p_a to O is at most R_s (an evader's R_s is ``sensing.evader_range``
   when set apart);
2. **communication** (pursuers only): the pursuers within R_s of each other form a
   graph; with ``neighbours`` each pursuer also knows what its neighbours sense (one
   hop), with ``multi-hop`` what every pursuer of its connected component senses;
3. **memory** (pursuers only): a pursuer remembers the last position it knew of each
   evader still in the game, and forgets it once it comes within R_s / 2 of it without
   sensing the evader there (the evader has gone; it then searches,
   :mod:`encircle.strategies.search`).

The evaders sense (step 1) but neither share nor remember. :class:`Knowledge` holds the
memory; :meth:`Knowledge.views` returns every robot's :class:`~encircle.core.View`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..core import Observation, View, observe, observe_several
from ..geometry._kernels import closest_point_polygon
from ..geometry.obstacles import ObstacleSet, obstacle_count, pack_obstacles, unpack
from ..world.scene import Scene
from ..world.sensing_range import SensingRange

__all__ = ["Knowledge", "obstacle_distances"]


@njit(cache=True, error_model="numpy")
def obstacle_distances(points, obstacles):
    """(k, m) distance [m] from each of ``points`` (k, 2) to each packed obstacle (0 inside)."""
    m = obstacle_count(obstacles)
    out = np.zeros((points.shape[0], m))
    if m == 0:
        return out
    vx, vy, _, _, _, _, offsets, _, _ = unpack(obstacles)
    for a in range(points.shape[0]):
        for o in range(m):
            _, _, d = closest_point_polygon(vx, vy, offsets[o], offsets[o + 1], points[a, 0], points[a, 1])
            out[a, o] = max(d, 0.0)
    return out


def _distances(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    return np.hypot(A[:, None, 0] - B[None, :, 0], A[:, None, 1] - B[None, :, 1])


class Knowledge:
    """The pursuers' memory of the evaders, and every robot's view of one step.

    ``scene`` is the planners' scene (its obstacles are the ones sensed), ``sensing`` the
    scenario's :class:`~encircle.world.sensing_range.SensingRange`.
    """

    def __init__(self, scene: Scene, sensing: SensingRange):
        self.scene = scene
        self.range = math.inf if sensing.range is None else float(sensing.range)
        #: The evaders' own range (``sensing.evader_range``, else ``range``).
        self.evader_range = math.inf if sensing.evaders is None else float(sensing.evaders)
        self.communication = sensing.communication
        sc = scene.scenario
        n, m = sc.pursuers.size, sc.evader.size
        self.pursuer_radii = sc.pursuers.radii
        #: (n, m, 2) each pursuer's last known position of each evader; (n, m) whether it has one.
        self.estimates = np.zeros((n, m, 2))
        self.remembered = np.zeros((n, m), dtype=bool)
        self._packed: dict[bytes, np.ndarray] = {}
        #: (n + m, m_o) bool: the obstacles each robot (pursuers, then evaders) knew at the
        #: last :meth:`views` (sensed, or for a pursuer also told of).
        self.known_obstacles = np.zeros((n + m, obstacle_count(scene.packed)), dtype=bool)

    def obstacles(self, known: np.ndarray) -> np.ndarray:
        """The packed set of the obstacles ``known`` (m_o,) bool: the scene's own when all are."""
        if known.all():
            return self.scene.packed
        key = np.packbits(known).tobytes()
        found = self._packed.get(key)
        if found is None:
            obstacles: ObstacleSet = self.scene.obstacles
            found = pack_obstacles([obstacles.polygon(int(o)) for o in np.flatnonzero(known)]).packed
            self._packed[key] = found
        return found

    def _shared(self, sensed: np.ndarray, linked: np.ndarray) -> np.ndarray:
        """(n, ·) bool: what each pursuer knows of ``sensed`` (n, ·) through ``linked`` (n, n)."""
        if self.communication == "none":
            return sensed
        reach = linked
        if self.communication == "multi-hop":
            while True:  # the transitive closure of the graph: its connected components
                wider = (reach.astype(np.int64) @ reach.astype(np.int64)) > 0
                if (wider == reach).all():
                    break
                reach = wider
        return (reach.astype(np.int64) @ sensed.astype(np.int64)) > 0

    def views(
        self, t: float, step: int, P: np.ndarray, E: np.ndarray, free: np.ndarray, held: np.ndarray
    ) -> tuple[tuple[View, ...], tuple[View, ...]]:
        """Every pursuer's and every evader's view at sample ``step`` (time ``t`` [s]).

        P : (n, 2) and E : (m, 2) true positions [m]; free : (m,) bool, the evaders in
        the game; held : (m,) [m], the disc of each evader out of it. Updates the memory.
        """
        R = self.range
        several = E.shape[0] > 1
        d_pp, d_pe, d_ee = _distances(P, P), _distances(P, E), _distances(E, E)
        packed = self.scene.packed
        linked = d_pp <= R
        p_sees_e = d_pe <= R
        p_sees_o = obstacle_distances(P, packed) <= R
        knows_p = self._shared(linked, linked)
        knows_e = self._shared(p_sees_e, linked)
        knows_o = self._shared(p_sees_o, linked)
        # Memory: the known evaders at their true positions; a remembered one is forgotten
        # within R_s / 2 of where it was last known, and once it left the game.
        est, mem = self.estimates, self.remembered
        near = np.hypot(*(est - P[:, None, :]).transpose(2, 0, 1)) <= 0.5 * R
        mem &= ~near & free[None, :]
        mem |= knows_e & free[None, :]
        est[knows_e] = np.broadcast_to(E, est.shape)[knows_e]
        radii = np.where(free, -1.0, held)
        pursuer_views = []
        for i in range(P.shape[0]):
            members = np.flatnonzero(knows_p[i])
            evs = np.flatnonzero(knows_e[i] | mem[i])
            positions = np.where(knows_e[i, evs, None], E[evs], est[i, evs])
            Pk = P[members]
            obs: Observation | None = None
            if free[evs].any():
                if several:
                    obs = observe_several(t, step, Pk, positions, free[evs], held[evs].copy())
                else:
                    obs = observe(t, step, Pk, positions[0])
            me = int(np.searchsorted(members, i))
            pursuer_views.append(
                View(obs, me, members, Pk, evs, positions, knows_e[i, evs], radii[evs], self.obstacles(knows_o[i]))
            )
        R_e = self.evader_range
        e_sees_o = obstacle_distances(E, packed) <= R_e
        self.known_obstacles = np.vstack([knows_o, e_sees_o])
        evader_views = []
        for k in range(E.shape[0]):
            sensed = np.flatnonzero(d_pe[:, k] <= R_e)
            evs = np.flatnonzero(d_ee[k] <= R_e) if several else np.zeros(1, dtype=np.int64)
            Pk = P[sensed]
            if several:
                obs = observe_several(t, step, Pk, E[evs], free[evs], held[evs].copy()) if len(sensed) else None
            else:
                obs = observe(t, step, Pk, E[0]) if len(sensed) else None
            me = int(np.searchsorted(evs, k))
            evader_views.append(
                View(
                    obs,
                    me,
                    sensed,
                    Pk,
                    evs,
                    E[evs],
                    np.ones(len(evs), dtype=bool),
                    radii[evs],
                    self.obstacles(e_sees_o[k]),
                )
            )
        return tuple(pursuer_views), tuple(evader_views)
