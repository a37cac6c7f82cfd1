"""Differential-drive (unicycle) mover: turn toward the goal, drive arcs inside S_i.

Each step holds (v, ω) constant, so the robot drives one circular arc
(:func:`encircle.dynamics.unicycle.step`). For |ωΔt| < π the arc lies in the triangle
of its start, its end and the apex of its end tangents
(:func:`encircle.dynamics.unicycle.arc_apex`); the mover accepts (v, ω) only when those
three points are in the robot's convex safe polygon, so the whole continuous-time path
is in S_i — the single integrator's guarantee (ALGORITHM.md §3), for an arc instead of
a segment. A kinematic unicycle stops instantly (v = 0 is always allowed, and turning
on the spot keeps the position), so the safe set of the current positions suffices.

Control law (per robot, goal g, heading error α = wrap(bearing(g − p) − θ)):
ω = sat(α/Δt, ω_max), |ωΔt| ≤ π/2; v = min(v_max, ‖g − p‖/Δt)·max(cos α, 0);
then v is reduced (bisection, 30 halvings) until the arc's triangle is in S_i.

The heading starts at 0 rad (facing +x) unless ``headings`` is given.
"""

from __future__ import annotations

import math
from typing import ClassVar

import numpy as np

from ..core import Plan
from ..dynamics import unicycle
from ..geometry._kernels import point_in_polygon
from ..world.scenario import Team
from ..world.scene import Scene
from .base import SolverStats

__all__ = ["DEFAULT_TURN_RATE", "UnicycleMover"]

#: ω_max [rad/s] when the scenario gives none.
DEFAULT_TURN_RATE = 2.0


class UnicycleMover:
    """Mover for one side of unicycles: state (x, y, θ), inputs |v| ≤ v_max, |ω| ≤ ω_max.

    ``velocities`` (k, 2) is the last (v cos θ, v sin θ) at the start of the step [m/s];
    ``headings`` (k,) [rad]; ``speeds`` and ``turn_rates`` the last inputs.
    """

    name: ClassVar[str] = "unicycle"

    def __init__(
        self,
        positions: np.ndarray,
        max_speed: float,
        dt: float,
        *,
        max_turn_rate: float | None = None,
        headings: np.ndarray | None = None,
    ):
        self._positions = np.array(positions, dtype=np.float64).reshape(-1, 2)
        k = self._positions.shape[0]
        self.max_speed = float(max_speed)
        self.max_turn_rate = float(max_turn_rate) if max_turn_rate is not None else DEFAULT_TURN_RATE
        self.dt = float(dt)
        self.headings = np.zeros(k) if headings is None else np.broadcast_to(np.asarray(headings, float), (k,)).copy()
        self.speeds = np.zeros(k)
        self.turn_rates = np.zeros(k)

    @classmethod
    def from_team(cls, team: Team, scene: Scene, dt: float) -> UnicycleMover:
        """The side at rest at the team's positions, facing +x, with its turn-rate limit."""
        return cls(team.positions, team.max_speed, dt, max_turn_rate=team.max_turn_rate)

    @property
    def positions(self) -> np.ndarray:
        return self._positions.copy()

    @property
    def velocities(self) -> np.ndarray:
        return np.column_stack([self.speeds * np.cos(self.headings), self.speeds * np.sin(self.headings)])

    def _inputs(self, p: np.ndarray, theta: float, goal: np.ndarray, safe: np.ndarray, k: int) -> tuple[float, float]:
        dt = self.dt
        dx, dy = goal[0] - p[0], goal[1] - p[1]
        dist = math.hypot(dx, dy)
        if dist <= 1e-12:
            return 0.0, 0.0
        alpha = math.remainder(math.atan2(dy, dx) - theta, 2.0 * math.pi)
        w_max = min(self.max_turn_rate, 0.5 * math.pi / dt)
        omega = max(-w_max, min(w_max, alpha / dt))
        v = min(self.max_speed, dist / dt) * max(math.cos(alpha), 0.0)
        if v <= 0.0:
            return 0.0, omega

        def fits(speed: float) -> bool:
            x1, y1, _ = unicycle.step(p[0], p[1], theta, speed, omega, dt)
            ax, ay = unicycle.arc_apex(p[0], p[1], theta, speed, omega, dt)
            return point_in_polygon(safe, k, x1, y1, p) and point_in_polygon(safe, k, ax, ay, p)

        if fits(v):
            return v, omega
        lo, hi = 0.0, v
        for _ in range(30):
            mid = 0.5 * (lo + hi)
            if fits(mid):
                lo = mid
            else:
                hi = mid
        return lo, omega

    def derivatives(self) -> dict[str, np.ndarray]:
        return {"velocities": self.velocities, "headings": self.headings.copy()}

    def solver_stats(self) -> SolverStats:
        return SolverStats()

    def move(
        self,
        plan: Plan,
        sensed: np.ndarray | None = None,
        *,
        known: np.ndarray | None = None,
        held: np.ndarray | None = None,
        stopped: np.ndarray | None = None,
    ) -> None:
        """One step toward ``plan.goals``. ``sensed`` (k, 2): the positions the plan was
        made from; the arc is checked from there, and driven from the true position — so
        with sensing error ≤ β the path stays within β of S_i. ``plan.safe`` is already
        cut by what each robot knows and by the held discs (``known``, ``held`` add
        nothing); ``stopped`` (k,) bool robots stay where they are, at rest."""
        start = self._positions if sensed is None else np.asarray(sensed, dtype=np.float64).reshape(-1, 2)
        for i in range(self._positions.shape[0]):
            if stopped is not None and stopped[i]:
                self.speeds[i], self.turn_rates[i] = 0.0, 0.0
                continue
            v, w = self._inputs(start[i], float(self.headings[i]), plan.goals[i], plan.safe[i], int(plan.safe_k[i]))
            self.speeds[i], self.turn_rates[i] = v, w
            p = self._positions[i]
            x, y, th = unicycle.step(p[0], p[1], float(self.headings[i]), v, w, self.dt)
            self._positions[i] = (x, y)
            self.headings[i] = math.remainder(th, 2.0 * math.pi)

    def committed_points(self) -> np.ndarray:
        """(k, 1, 2) each robot's position [m]: a kinematic unicycle stops at once."""
        return self._positions[:, None, :].copy()

    def disturb(self, displacement: np.ndarray) -> None:
        """Actuation noise: shift each robot by (k, 2) [m]."""
        self._positions += np.asarray(displacement, dtype=np.float64).reshape(-1, 2)
