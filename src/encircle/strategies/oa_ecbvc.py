"""OA-ECBVC pursuers: encircle, then capture (paper §IV, ALGORITHM.md §3–§4).

Equation-to-code map
--------------------
==========================  ============================================================
Eq. (8) box half-sizes      :func:`encircle.cells.eq8_half`
Eqs. (10)–(12) cells        :func:`encircle.cells.pursuer_cells_kernel`
Eqs. (13)–(14) goal C_i     area centroid of V_i, in the same kernel
Eq. (15) shrinking E        :func:`box_half_rule` (capture phase), D from
                            :func:`shrink_distance`
§4 encircled                d_e < 0 (``Observation.encirclement_distance``, Eq. 1)
§4 losing encirclement      d_e > ``loss_hysteresis`` while capturing → back to Eq. (8)
                            (:func:`box_half_rule`, which counts the losses)
several evaders             :meth:`OAECBVC._plan_several`: pursuers assigned to evaders
                            (:class:`~encircle.strategies.assignment.Groups`); each
                            group runs :meth:`OAECBVC._box_half` (Eqs. 8, 15, phases) over
                            its own pursuers and evader, in its own state;
                            V_i = S_i ∩ E_g, S_i cut by every robot
                            (:func:`encircle.cells.pursuer_cells_multi_kernel`)
limited sensing             each pursuer plans on its own View with its own state (phase,
                            box, assignment), the rows above over the pursuers, evaders
                            and obstacles it knows, or searches
                            (:class:`encircle.sim.side.Side`, as every strategy)
==========================  ============================================================

The phase and box rule is compiled (:func:`box_half_rule`): this strategy and the
batched engine (:mod:`encircle.batch`) call the same function.

The shrink step D (undefined in the paper) is a parameter: ``shrink="speed"`` uses
D = ``shrink_gain`` · v_p,max · Δt, one value shared by every pursuer so they agree on
E; ``shrink="displacement"`` uses D = ``shrink_gain`` · the team's mean displacement in
the previous step.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..cells import eq8_half, pursuer_cells_kernel, pursuer_cells_multi_kernel
from ..core import Observation, Plan, observe
from ..geometry.exact import numpy_sum
from ..world.scene import Scene
from .assignment import Groups
from .base import Strategy, builtin

__all__ = ["CAPTURING", "ENCIRCLING", "OAECBVC", "box_half_rule", "shrink_distance"]

ENCIRCLING, CAPTURING = 0, 1


@njit(cache=True, error_model="numpy")
def shrink_distance(pursuers, previous, has_previous, displacement, gain, speed_step):
    """D of Eq. (15) [m]: ``speed_step`` = gain·v_p,max·Δt, or with ``displacement`` (and
    a ``previous`` (n, 2) plan's positions) gain × the team's mean displacement since."""
    if not displacement or not has_previous:
        return speed_step
    n = pursuers.shape[0]
    moved = np.empty(n)
    for i in range(n):
        dx = pursuers[i, 0] - previous[i, 0]
        dy = pursuers[i, 1] - previous[i, 1]
        moved[i] = math.sqrt(dx * dx + dy * dy)
    return gain * (numpy_sum(moved, n) / n)


@njit(cache=True, error_model="numpy")
def box_half_rule(phase, losses, half_x, half_y, pursuers, evader, d_e, floor, loss_hysteresis, min_half, shrink):
    """One plan's phase change and the half-sizes Δ of E (ALGORITHM.md §4).

    phase, losses : the state before this plan; (half_x, half_y) : Δ of the last
    capture-phase plan [m]; pursuers (n, 2), evader (2,) [m]; d_e : Eq. (1) [m];
    floor : ``encircle_min_half`` [m] (NaN: none); loss_hysteresis : ε [m]; min_half :
    Δ_min [m]; shrink : D [m] (:func:`shrink_distance`).

    Returns (phase, losses, hx, hy, half_x, half_y): the new state and Δ of this plan's
    E — Eq. (8) (floored) while encircling, Eq. (15) while capturing.
    """
    hx, hy = eq8_half(pursuers, evader)
    if not math.isnan(floor):
        hx = max(hx, floor)
        hy = max(hy, floor)
    if phase == CAPTURING and d_e > loss_hysteresis:
        phase = ENCIRCLING
        losses += 1
    elif phase == ENCIRCLING and d_e < 0.0:
        phase = CAPTURING
        half_x = hx
        half_y = hy
    if phase == ENCIRCLING:
        return phase, losses, hx, hy, half_x, half_y
    half_x = max(min_half, min(half_x - shrink, hx))
    half_y = max(min_half, min(half_y - shrink, hy))
    return phase, losses, half_x, half_y, half_x, half_y


@builtin("oa-ecbvc")
class OAECBVC(Strategy):
    """Obstacle-aware evader-centred bounded Voronoi cells (the paper's method)."""

    def reset(self, scene: Scene, rng: np.random.Generator) -> None:
        super().reset(scene, rng)
        sc = scene.scenario
        self._radii = np.ascontiguousarray(sc.pursuers.radii)
        self._obstacles = scene.packed
        self._min_half = self.params.min_box_half or sc.capture_radius / math.sqrt(2.0)
        self.phase = ENCIRCLING
        self.losses = 0
        self.half = eq8_half(sc.pursuers.positions, sc.evader.positions[0])
        self._speed_step = self.params.shrink_gain * sc.pursuers.max_speed * sc.dt
        self._previous: np.ndarray | None = None
        #: Several evaders: the assignment, and one OAECBVC per chased evader holding its
        #: group's phase and box.
        self._groups = Groups(self.mind, self.params.assigner())

    def know(self, radii, obstacles, members, evaders) -> None:
        super().know(radii, obstacles, members, evaders)
        self._groups.know(members, evaders, self.params.assigner())

    def regroup(self) -> None:
        self._previous = None  # the displacement shrink restarts with the new members

    def _box_half(self, obs: Observation) -> tuple[float, float]:
        """Δ of E: Eq. (8) while encircling, Eq. (15) while capturing (:func:`box_half_rule`)."""
        p = self.params
        previous = self._previous
        shrink = shrink_distance(
            obs.pursuers,
            obs.pursuers if previous is None else previous,
            previous is not None,
            p.shrink == "displacement",
            float(p.shrink_gain),
            self._speed_step,
        )
        floor = math.nan if p.encircle_min_half is None else float(p.encircle_min_half)
        self.phase, self.losses, hx, hy, half_x, half_y = box_half_rule(
            self.phase, self.losses, self.half[0], self.half[1], obs.pursuers, obs.evader, obs.encirclement_distance,
            floor, float(p.loss_hysteresis), float(self._min_half), shrink,
        )
        self.half = (half_x, half_y)
        return hx, hy

    def plan(self, obs: Observation) -> Plan:
        if obs.several:
            return self._plan_several(obs)
        hx, hy = self._box_half(obs)
        if self.params.shrink == "displacement":
            self._previous = obs.pursuers.copy()
        e = obs.evader
        box = np.array([e[0] - hx, e[1] - hy, e[0] + hx, e[1] + hy])
        polygons, goals, counts = pursuer_cells_kernel(obs.pursuers, self._radii, e, box, self._obstacles)
        info = {"phase": self.phase, "box": box, "goal_flags": counts[:, 2]}
        return Plan(goals, polygons[:, 0:2], counts[:, 0], polygons[:, 2:4], counts[:, 1], info)

    def _plan_several(self, obs: Observation) -> Plan:
        """One step with several evaders: assign, then each group's box and phase by
        :meth:`_box_half` on the group's own Observation, then every cell at once."""
        assert obs.evaders is not None and obs.free is not None and obs.evader_radii is not None
        E = obs.evaders
        targets, groups = self._groups.split(obs.pursuers, E, obs.free)
        m = len(E)
        boxes = np.full((m, 4), np.nan)
        phases = np.full(m, -1, dtype=np.int8)
        for k, members, group in groups:
            P = obs.pursuers[members]
            hx, hy = group._box_half(observe(obs.t, obs.step, P, E[k]))
            if self.params.shrink == "displacement":
                group._previous = P.copy()
            e = E[k]
            boxes[k] = (e[0] - hx, e[1] - hy, e[0] + hx, e[1] + hy)
            phases[k] = group.phase
        polygons, goals, counts = pursuer_cells_multi_kernel(
            obs.pursuers, self._radii, E, obs.evader_radii, obs.free, targets, boxes, self._obstacles
        )
        info = {
            "phase": int(phases[0]),
            "box": boxes[0],
            "goal_flags": counts[:, 2],
            "assignment": targets.copy(),
            "phases": phases,
            "boxes": boxes,
        }
        return Plan(goals, polygons[:, 0:2], counts[:, 0], polygons[:, 2:4], counts[:, 1], info)
