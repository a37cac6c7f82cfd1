"""The clamped single-integrator controller (paper Eqs. 16–17, corrected in ALGORITHM.md §3).

v_i = sat((C_i − p_i)/Δt, v_max): the next position p_i + v_i Δt lies on the segment
[p_i, C_i]. Both ends lie in the convex safe polygon, so the whole step does: this is
the collision-avoidance guarantee. (Eq. 17 as printed always moves at full speed and
overshoots the goal.)
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..core import Plan

__all__ = ["ClampedSingleIntegrator", "clamped_step"]


@njit(cache=True, error_model="numpy")
def clamped_step(positions, goals, max_speed, dt):
    """Next positions (k, 2): each goal if within ``max_speed·dt``, else that far toward it.

    Goals within reach are landed on exactly, so no round-off carries a robot past them.
    """
    out = np.empty_like(positions)
    reach = max_speed * dt
    for i in range(positions.shape[0]):
        dx = goals[i, 0] - positions[i, 0]
        dy = goals[i, 1] - positions[i, 1]
        d = math.sqrt(dx * dx + dy * dy)
        if d <= reach:
            out[i, 0] = goals[i, 0]
            out[i, 1] = goals[i, 1]
        else:
            f = reach / d
            out[i, 0] = positions[i, 0] + f * dx
            out[i, 1] = positions[i, 1] + f * dy
    return out


class ClampedSingleIntegrator:
    """Mover for one side: single-integrator state (positions), a Plan in, next positions out.

    ``velocities`` (k, 2) [m/s] is the last commanded velocity (p⁺ − p)/Δt.
    """

    name = "single"
    #: Under sensing uncertainty the robot commands v = sat((C − p̂)/Δt) from the position
    #: p̂ it senses, as a real robot does; its true position moves by v Δt.
    plans_from_observed = True

    def __init__(self, positions: np.ndarray, max_speed: float, dt: float):
        self.positions = np.array(positions, dtype=np.float64)
        self.max_speed = float(max_speed)
        self.dt = float(dt)
        self._previous = self.positions

    @property
    def velocities(self) -> np.ndarray:
        return (self.positions - self._previous) / self.dt

    def move(self, plan: Plan, observed: np.ndarray | None = None) -> np.ndarray:
        self._previous = self.positions
        if observed is None:
            self.positions = clamped_step(self.positions, plan.goals, self.max_speed, self.dt)
        else:
            self.positions = self.positions + (clamped_step(observed, plan.goals, self.max_speed, self.dt) - observed)
        return self.positions
