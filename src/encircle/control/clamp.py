"""The clamped single-integrator controller (paper Eqs. 16–17, corrected in ALGORITHM.md §3).

v_i = sat((C_i − p_i)/Δt, v_max): the next position p_i + v_i Δt lies on the segment
[p_i, C_i]. Both ends lie in the convex safe polygon, so the whole step does: this is
the collision-avoidance guarantee. (Eq. 17 as printed always moves at full speed and
overshoots the goal.)
"""

from __future__ import annotations

import math
from typing import ClassVar

import numpy as np
from numba import njit

from ..core import Plan
from ..world.scenario import Team
from ..world.scene import Scene
from .base import SolverStats

__all__ = ["SingleIntegratorMover", "clamped_step", "clamped_step_into"]


@njit(cache=True, error_model="numpy")
def clamped_step(positions, goals, max_speed, dt):
    """Next positions (k, 2): each goal if within ``max_speed·dt``, else that far toward it.

    Goals within reach are landed on exactly, so no round-off carries a robot past them.
    """
    out = np.empty_like(positions)
    clamped_step_into(positions, goals, max_speed, dt, out)
    return out


@njit(cache=True, error_model="numpy")
def clamped_step_into(positions, goals, max_speed, dt, out):
    """:func:`clamped_step` written into ``out`` (k, 2) (which may be ``positions``):
    the form the batched engine (:mod:`encircle.batch`) calls, without allocating."""
    reach = max_speed * dt
    for i in range(positions.shape[0]):
        px = positions[i, 0]
        py = positions[i, 1]
        dx = goals[i, 0] - px
        dy = goals[i, 1] - py
        d = math.sqrt(dx * dx + dy * dy)
        if d <= reach:
            out[i, 0] = goals[i, 0]
            out[i, 1] = goals[i, 1]
        else:
            f = reach / d
            out[i, 0] = px + f * dx
            out[i, 1] = py + f * dy


class SingleIntegratorMover:
    """Mover for one side of single integrators (:mod:`encircle.dynamics.single`): the
    state is the positions; a Plan in, the clamped step toward each goal out.

    Under sensing uncertainty the robot commands v = sat((C − p̂)/Δt, v_max) from the
    position p̂ it senses, as a real robot does, and its true position moves by v·Δt.
    """

    name: ClassVar[str] = "single"

    def __init__(self, positions: np.ndarray, max_speed: float, dt: float):
        self._positions = np.array(positions, dtype=np.float64)
        self.max_speed = float(max_speed)
        self.dt = float(dt)

    @classmethod
    def from_team(cls, team: Team, scene: Scene, dt: float) -> SingleIntegratorMover:
        return cls(team.positions, team.max_speed, dt)

    @property
    def positions(self) -> np.ndarray:
        return self._positions.copy()

    def move(
        self,
        plan: Plan,
        sensed: np.ndarray | None = None,
        *,
        known: np.ndarray | None = None,
        held: np.ndarray | None = None,
        stopped: np.ndarray | None = None,
    ) -> None:
        """The clamped step toward each goal, inside ``plan.safe`` (already cut by what
        each robot knows and by the held discs, so ``known`` and ``held`` add nothing);
        ``stopped`` (k,) bool robots stay where they are."""
        before = self._positions
        if sensed is None:
            self._positions = clamped_step(self._positions, plan.goals, self.max_speed, self.dt)
        else:
            self._positions = self._positions + (clamped_step(sensed, plan.goals, self.max_speed, self.dt) - sensed)
        if stopped is not None and stopped.any():
            self._positions[stopped] = before[stopped]

    def place(self, i: int, position: np.ndarray) -> None:
        """Put robot ``i`` at ``position`` (2,) [m] for this step instead: a robot whose
        velocity someone else commands (a learner of :mod:`encircle.envs`)."""
        self._positions[i] = position

    def committed_points(self) -> np.ndarray:
        """(k, 1, 2) each robot's position [m]: a single integrator stops at once."""
        return self._positions[:, None, :].copy()

    def disturb(self, displacement: np.ndarray) -> None:
        self._positions = self._positions + np.asarray(displacement, dtype=np.float64).reshape(-1, 2)

    def derivatives(self) -> dict[str, np.ndarray]:
        return {}

    def solver_stats(self) -> SolverStats | None:
        return None
