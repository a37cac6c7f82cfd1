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
                            (:class:`~encircle.strategies.assignment.Assigner`); each
                            group runs :meth:`OAECBVC._box_half` (Eqs. 8, 15, phases) over
                            its own pursuers and evader, in its own state;
                            V_i = S_i ∩ E_g, S_i cut by every robot
                            (:func:`encircle.cells.pursuer_cells_multi_kernel`)
limited sensing             :meth:`OAECBVC._plan_views`: each pursuer plans on its own
                            View with its own state (phase, box, assignment) — the rows
                            above over the pursuers, evaders and obstacles it knows —
                            or searches (:mod:`~encircle.strategies.search`)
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
from .assignment import Assigner
from .base import Strategy, builtin
from .search import Sweep, search_step_kernel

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

    several_evaders = True
    limited_sensing = True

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
        #: group's phase and box (its members, to restart the displacement shrink).
        self._assigner = Assigner(self.params.min_group, self.params.reassign_hysteresis)
        self._groups: dict[int, tuple[OAECBVC, np.ndarray]] = {}
        #: Limited sensing: each pursuer's own planner state and search state (built on
        #: the first View).
        self._minds: list[OAECBVC] = []
        self._sweeps: list[Sweep] = []
        self._known: tuple[np.ndarray, np.ndarray] | None = None  # a mind's: its View's members, evaders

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
        if obs.views is not None:
            return self._plan_views(obs)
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
        targets = self._assigner(obs.pursuers, E, obs.free)
        m = len(E)
        boxes = np.full((m, 4), np.nan)
        phases = np.full(m, -1, dtype=np.int8)
        groups: dict[int, tuple[OAECBVC, np.ndarray]] = {}
        for k in np.unique(targets).tolist():
            members = targets == k
            group, known = self._groups.get(k) or (self._group(), members)
            if not np.array_equal(members, known):
                group._previous = None  # the displacement shrink restarts with the new members
            P = obs.pursuers[members]
            hx, hy = group._box_half(observe(obs.t, obs.step, P, E[k]))
            if self.params.shrink == "displacement":
                group._previous = P.copy()
            e = E[k]
            boxes[k] = (e[0] - hx, e[1] - hy, e[0] + hx, e[1] + hy)
            phases[k] = group.phase
            groups[k] = (group, members)
        self._groups = groups  # groups of evaders no longer chased are dropped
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

    def _plan_views(self, obs: Observation) -> Plan:
        """One step under limited sensing: pursuer i plans on its View alone. Knowing of
        an evader, its own state (``_minds[i]``) runs :meth:`plan` on the View's
        Observation — the known pursuers' radii, the known obstacles — and pursuer i
        takes its own row; knowing of none, it searches (``_sweeps[i]``). With every
        position known, every mind sees the team's Observation: the plan is the one of
        global information, bit for bit."""
        assert obs.views is not None
        sc = self.scene.scenario
        n, m, K = sc.pursuers.size, sc.evader.size, self.scene.max_vertices
        if not self._minds:
            R = sc.sensing.range if sc.sensing is not None and sc.sensing.range is not None else math.inf
            self._minds = [self._group() for _ in range(n)]
            span = max(sc.world.xmax - sc.world.xmin, sc.world.ymax - sc.world.ymin)
            self._sweeps = [Sweep(sc, i, min(R, span)) for i in range(n)]
        goals = np.empty((n, 2))
        safe = np.zeros((n, 2, K))
        safe_k = np.zeros(n, dtype=np.int64)
        cell = np.zeros((n, 2, K))
        cell_k = np.zeros(n, dtype=np.int64)
        flags = np.zeros(n, dtype=np.int64)
        assignment = np.full(n, -1, dtype=np.int16)
        phases = np.full(m, -1, dtype=np.int8)
        boxes = np.full((m, 4), np.nan)
        lead: dict = {}
        step_length = sc.pursuers.max_speed * sc.dt
        for i, view in enumerate(obs.views):
            radii = self._radii[view.members]
            if view.obs is None:
                mind, sweep = self._minds[i], self._sweeps[i]
                if not sweep.searching:
                    mind.reset(self.scene, self.rng)  # the phase and box start afresh on re-acquiring
                target = sweep.waypoint(view.pursuers[view.me])
                polygon, k, goal = search_step_kernel(
                    view.me,
                    view.pursuers,
                    radii,
                    view.evader_positions,
                    view.evader_radii,
                    target,
                    step_length,
                    view.obstacles,
                    K,
                )
                goals[i], safe[i], cell[i], safe_k[i], cell_k[i] = goal, polygon, polygon, k, k
                continue
            self._sweeps[i].stop()
            mind = self._minds[i]
            if m > 1:
                mind._know(view.members, view.evaders)
            mind._radii = np.ascontiguousarray(radii)
            mind._obstacles = view.obstacles
            plan = mind.plan(view.obs)
            me = view.me
            goals[i] = plan.goals[me]
            assert plan.cell is not None and plan.cell_k is not None
            safe_k[i], cell_k[i] = plan.safe_k[me], plan.cell_k[me]
            safe[i, :, : plan.safe.shape[2]] = plan.safe[me]
            cell[i, :, : plan.cell.shape[2]] = plan.cell[me]
            flags[i] = plan.info["goal_flags"][me]
            if m > 1:
                assignment[i] = view.evaders[plan.info["assignment"][me]]
            if not lead:
                lead = plan.info
                if m > 1:
                    phases[view.evaders] = plan.info["phases"]
                    boxes[view.evaders] = plan.info["boxes"]
        info: dict = {"goal_flags": flags, "searching": int(sum(v.obs is None for v in obs.views))}
        if m > 1:
            info |= {"assignment": assignment, "phases": phases, "boxes": boxes}
            info |= {"phase": int(phases[0]), "box": boxes[0]}
        elif lead:
            info |= {"phase": lead["phase"], "box": lead["box"]}
        return Plan(goals, safe, safe_k, cell, cell_k, info)

    def _know(self, members: np.ndarray, evaders: np.ndarray) -> None:
        """A mind's known team changed (several evaders): its assignment is solved
        afresh, and its groups are kept for the evaders it still knows (their rows in
        the View's Observation change with the known evaders)."""
        if (
            self._known is not None
            and np.array_equal(self._known[0], members)
            and np.array_equal(self._known[1], evaders)
        ):
            return
        if self._known is not None:
            self._assigner = Assigner(self.params.min_group, self.params.reassign_hysteresis)
            row = {int(e): j for j, e in enumerate(evaders)}
            was = self._known[1]
            self._groups = {row[int(was[k])]: g for k, g in self._groups.items() if int(was[k]) in row}
        self._known = (members, evaders)

    def _group(self) -> OAECBVC:
        """A fresh group state: a strategy of this class and parameters, reset on this scene."""
        group = type(self)(self.params)
        group.reset(self.scene, self.rng)
        return group
