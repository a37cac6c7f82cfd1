"""The static part of a trial, prepared once for the planners and movers."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..cells import max_vertices
from ..geometry.obstacles import ObstacleSet, pack_obstacles
from .scenario import Scenario

__all__ = ["Scene"]


@dataclass(frozen=True, eq=False)
class Scene:
    """Scenario, packed obstacles and the size of the polygon buffers (vertices per cell)."""

    scenario: Scenario
    obstacles: ObstacleSet
    max_vertices: int

    @classmethod
    def from_scenario(cls, scenario: Scenario) -> Scene:
        obs = pack_obstacles(scenario.obstacles)
        # Every robot but the cell's own cuts it: n + m − 1 others (n with one evader).
        return cls(scenario, obs, max_vertices(scenario.pursuers.size + scenario.evader.size - 1, obs.count))

    @property
    def packed(self) -> np.ndarray:
        """The obstacles as the compiled kernels take them: one (L,) int64 buffer
        (``ObstacleSet.packed``; :func:`encircle.geometry.obstacles.unpack` names its parts)."""
        return self.obstacles.packed
