"""The clamped single-integrator controller (paper Eqs. 16–17, corrected in ALGORITHM.md §3).

v_i = sat((C_i − p_i)/Δt, v_max): the next position p_i + v_i Δt lies on the segment
[p_i, C_i]. Both ends lie in the convex safe polygon, so the whole step does: this is
the collision-avoidance guarantee. (Eq. 17 as printed always moves at full speed and
overshoots the goal.)
"""

from __future__ import annotations

import numpy as np

from ..strategies.base import Plan

__all__ = ["clamped_step", "ClampedSingleIntegrator"]


def clamped_step(positions: np.ndarray, goals: np.ndarray, max_speed: float, dt: float) -> np.ndarray:
    """Next positions (k, 2): each goal if within ``max_speed·dt``, else that far toward it.

    Goals within reach are landed on exactly, so no round-off carries a robot past them.
    """
    d = goals - positions
    dist = np.hypot(d[:, 0], d[:, 1])
    reach = max_speed * dt
    frac = np.where(dist > reach, reach / np.where(dist > 0.0, dist, 1.0), 1.0)
    return np.where((dist <= reach)[:, None], goals, positions + d * frac[:, None])


class ClampedSingleIntegrator:
    """Mover for one side: single-integrator state (positions), a Plan in, next positions out.

    ``velocities`` (k, 2) [m/s] holds the last commanded velocity (p⁺ − p)/Δt.
    """

    name = "single"

    def __init__(self, positions: np.ndarray, max_speed: float, dt: float):
        self.positions = np.array(positions, dtype=np.float64)
        self.velocities = np.zeros_like(self.positions)
        self.max_speed = float(max_speed)
        self.dt = float(dt)

    def move(self, plan: Plan) -> np.ndarray:
        nxt = clamped_step(self.positions, plan.goals, self.max_speed, self.dt)
        self.velocities = (nxt - self.positions) / self.dt
        self.positions = nxt
        return nxt
