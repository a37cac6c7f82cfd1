"""Triple-integrator mover (paper Eqs. 18–19): MPC toward the goal inside the safe set.

Each robot of a side holds its state x = [p, v, a] and a *committed plan*: N pieces of
constant jerk from the current state, ending at rest (v = a = 0), all of whose Bézier
control points satisfied the constraints when it was planned. One step:

1. T_i = the control points of every robot's committed plan; the planning set P_i is
   built from them (:func:`encircle.control.tails.committed_halfplanes`): separating
   lines between the T's split each free gap, obstacles' lines through their closest
   points, the strategy's safe polygon where T_i satisfies it.
2. Each robot solves its QP (:class:`encircle.control.mpc.TripleMPC`) inside P_i;
   the answer is checked exactly and, if needed, blended with the committed plan.
   If the QP is infeasible or the solver fails, the robot keeps flying its committed
   plan — the *fallback*: braking to rest inside P_i. Fallbacks are counted.
3. Every robot executes the first piece; the rest of its plan (plus a rest piece)
   becomes the new committed plan.

Why no collision can happen, in continuous time
-----------------------------------------------
*Disjointness.* At step k, the sets P_i(k) of two robots are separated by r_i + r_j
(their separating line is shared and each side keeps half the free gap) and each P_i(k)
is r_i away from every obstacle. Any motion of robot i that stays in P_i(k) during
[t_k, t_{k+1}] is therefore collision-free, whatever the others do inside theirs.

*Containment of the motion.* The position over a step is a cubic; it lies in the convex
hull of its four Bézier control points, and the QP (or the committed plan) puts those
points in P_i(k). Piece 0's first three control points depend on x_i(k) only; they are
points of the committed plan, hence in P_i(k) by construction (step 1).

*Recursive feasibility — the part that S_i of the current positions cannot give.* A
robot that moves into step k + 1 with velocity cannot stop on the spot: S_i(k + 1),
built from positions only, can cut off every trajectory it can still fly (two robots
closing in on each other see a bisector their braking distance crosses). The committed
plan is the fix: it starts at x_i(k + 1), ends at rest, respects every limit, and by
construction lies inside P_i(k + 1), because P_i(k + 1) is built around it. So the QP of
step k + 1 is always feasible (the committed plan is a solution), and the fallback is
always available. After N fallbacks in a row the robot is at rest and the plan is "stay".

*Round-off.* A QP solver answers to its own tolerance and arithmetic only;
:meth:`TripleMPC.solve` zeroes v_N and a_N and accepts a plan only if every inequality
holds with a round-off depth to spare (never a tolerance to the outside, so round-off
cannot ratchet a robot sliding along its boundary), blending it with the committed plan
otherwise (the constraints are affine in the jerks).

For robots at rest the planning set is the paper's S_i (closest points of two points
are the points), so the single- and triple-integrator guarantees coincide there.
Pursuer–evader separation is not a constraint (capture at r_c ends that evader's game
first, as for the single integrator); an evader out of the game is a static disc
(``held``) cut like an obstacle, and in its own side's mover it is ``stopped`` at rest.
Under limited sensing a robot uses only the committed plans of the teammates it knows
(``known``): plans stay within v_max·N·Δt of their robot, so farther pairs cannot meet
(docs/sensing.md, the minimum range). With actuation noise (:meth:`disturb`), the plan is
shifted with the robot; the step's motion then lies within the disturbance bound of
P_i(k), which the declared error bound (radius inflation) covers.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from ..core import Plan
from ..geometry.obstacles import ObstacleSet, pack_obstacles
from ..world.scenario import Team
from ..world.scene import Scene
from .base import SolverStats
from .mpc import MPCSettings, TripleMPC
from .tails import committed_halfplanes, committed_halfplanes_known

__all__ = ["TripleIntegratorMover", "default_limits"]


def default_limits(max_speed: float) -> tuple[float, float]:
    """(a_max [m/s²], j_max [m/s³]) when a scenario gives none: 2·v_max and 10·v_max,
    so a robot at full speed brakes to rest in about 0.7 s (within a 1 s horizon)."""
    return 2.0 * max_speed, 10.0 * max_speed


class TripleIntegratorMover:
    """Mover for one side of triple integrators.

    Parameters
    ----------
    positions : (k, 2) start positions [m] (the robots start at rest).
    max_speed : v_max [m/s]; dt : Δt [s].
    max_acceleration, max_jerk : a_max [m/s²], j_max [m/s³] (None: :func:`default_limits`).
    radii : (k,) safety radii [m] (already inflated by any declared error bound).
    obstacles : ObstacleSet or sequence of polygons.
    settings : :class:`MPCSettings` (horizon, weights, solver tolerances).
    """

    name: ClassVar[str] = "triple"

    def __init__(
        self,
        positions: np.ndarray,
        max_speed: float,
        dt: float,
        *,
        max_acceleration: float | None = None,
        max_jerk: float | None = None,
        radii: np.ndarray | None = None,
        obstacles: ObstacleSet | None = None,
        settings: MPCSettings | None = None,
    ):
        P = np.array(positions, dtype=np.float64).reshape(-1, 2)
        k = P.shape[0]
        a_def, j_def = default_limits(float(max_speed))
        self.max_speed = float(max_speed)
        self.max_acceleration = float(max_acceleration) if max_acceleration is not None else a_def
        self.max_jerk = float(max_jerk) if max_jerk is not None else j_def
        self.dt = float(dt)
        self.settings = settings or MPCSettings()
        N = self.settings.horizon_steps
        self.radii = np.zeros(k) if radii is None else np.broadcast_to(np.asarray(radii, float), (k,)).copy()
        self.obstacles = pack_obstacles(obstacles if obstacles is not None else ())
        self.state = np.zeros((k, 6))
        self.state[:, 0:2] = P
        # Committed plans: states (k, N + 1, 6) from the current state, jerks (k, N, 2).
        self.plan_states = np.repeat(self.state[:, None, :], N + 1, axis=1)
        self.plan_jerks = np.zeros((k, N, 2))
        self.solvers = [
            TripleMPC(self.dt, self.max_speed, self.max_acceleration, self.max_jerk, self.settings) for _ in range(k)
        ]
        self.solve_ms: list[float] = []
        self.statuses = {"solved": 0, "repaired": 0, "fallback": 0}

    @classmethod
    def from_team(cls, team: Team, scene: Scene, dt: float) -> TripleIntegratorMover:
        """The side at rest at the team's positions, with its limits (None: defaults), its
        radii, the scene's obstacles and the scenario's planner settings."""
        return cls(
            team.positions,
            team.max_speed,
            dt,
            max_acceleration=team.max_acceleration,
            max_jerk=team.max_jerk,
            radii=team.radii,
            obstacles=scene.obstacles,
            settings=scene.scenario.mpc,
        )

    @property
    def positions(self) -> np.ndarray:
        return self.state[:, 0:2].copy()

    @property
    def velocities(self) -> np.ndarray:
        return self.state[:, 2:4].copy()

    @property
    def accelerations(self) -> np.ndarray:
        return self.state[:, 4:6].copy()

    def control_points(self) -> np.ndarray:
        """(k, 3N + 1, 2) Bézier control points of every committed plan."""
        X, J, dt = self.plan_states, self.plan_jerks, self.dt
        k, N = J.shape[0], J.shape[1]
        out = np.empty((k, 3 * N + 1, 2))
        p, v, a = X[:, :-1, 0:2], X[:, :-1, 2:4], X[:, :-1, 4:6]
        out[:, 0:-1:3] = p
        out[:, 1::3] = p + v * (dt / 3.0)
        out[:, 2::3] = p + v * (2.0 * dt / 3.0) + a * (dt * dt / 6.0)
        out[:, -1] = X[:, -1, 0:2]
        return out

    def derivatives(self) -> dict[str, np.ndarray]:
        return {"velocities": self.velocities, "accelerations": self.accelerations}

    def solver_stats(self) -> SolverStats:
        return SolverStats(tuple(self.solve_ms), self.statuses["fallback"])

    def move(
        self,
        plan: Plan,
        sensed: np.ndarray | None = None,
        *,
        known: np.ndarray | None = None,
        held: np.ndarray | None = None,
        stopped: np.ndarray | None = None,
    ) -> None:
        """One step inside the planning sets built around the committed plans. ``sensed``
        is not used: the planner separates robots by their committed plans, which each
        robot knows exactly; sensing error moves only the goals (module docstring).

        ``known`` (k, k) bool: robot i uses robot j's committed plan only where
        ``known[i, j]`` (None: every plan; docs/sensing.md says when that is safe).
        ``held`` (h, 3) [x, y, ρ] [m]: static discs every robot keeps clear of, cut like
        obstacles (evaders out of the game). ``stopped`` (k,) bool: robots out of the
        game; they stop where they are, at rest, and their plan is "stay"."""
        k = self.state.shape[0]
        N = self.settings.horizon_steps
        if stopped is not None and stopped.any():
            self.state[stopped, 2:] = 0.0
            self.plan_states[stopped] = self.state[stopped, None, :]
            self.plan_jerks[stopped] = 0.0
        reach = np.full(k, self.max_speed * N * self.dt * (1.0 + 1e-9) + 1e-9)
        discs = np.empty((0, 3)) if held is None else np.ascontiguousarray(held, dtype=np.float64).reshape(-1, 3)
        K = plan.safe.shape[2]
        H = 4 + k + self.obstacles.count + discs.shape[0] + K
        out = np.empty((k, H, 3))
        args = (
            self.control_points(), self.radii, self.state[:, 0:2].copy(), reach,
            np.ascontiguousarray(plan.safe), np.ascontiguousarray(plan.safe_k, dtype=np.int64),
            self.obstacles.packed,
        )
        if known is None and not discs.shape[0]:
            counts = committed_halfplanes(*args, out)
        else:
            mask = np.ones((k, k), dtype=np.bool_) if known is None else np.ascontiguousarray(known, dtype=np.bool_)
            counts = committed_halfplanes_known(*args, mask, discs, out)
        new_states = np.empty_like(self.plan_states)
        new_jerks = np.empty_like(self.plan_jerks)
        for i in range(k):
            if stopped is not None and stopped[i]:
                new_states[i], new_jerks[i] = self.plan_states[i], 0.0
                continue
            res = self.solvers[i].solve(self.state[i], plan.goals[i], out[i, : counts[i]], self.plan_jerks[i])
            self.solve_ms.append(res.solve_ms)
            self.statuses[res.status] += 1
            new_states[i, :-1] = res.states[1:]
            new_states[i, -1] = res.states[-1]
            new_jerks[i, :-1] = res.jerks[1:]
            new_jerks[i, -1] = 0.0
        self.plan_states, self.plan_jerks = new_states, new_jerks
        self.state = new_states[:, 0].copy()

    def committed_points(self) -> np.ndarray:
        """(k, 3N + 1, 2) points whose convex hull holds each robot's path until it is at
        rest: the control points of its committed plan [m]."""
        return self.control_points()

    def disturb(self, displacement: np.ndarray) -> None:
        """Actuation noise: shift each robot (and its committed plan) by (k, 2) [m]."""
        d = np.asarray(displacement, dtype=np.float64).reshape(-1, 2)
        self.state[:, 0:2] += d
        self.plan_states[:, :, 0:2] += d[:, None, :]
