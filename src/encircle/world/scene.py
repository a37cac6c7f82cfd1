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
        return cls(scenario, obs, max_vertices(scenario.pursuers.size, obs.count))

    @property
    def packed(self) -> tuple[np.ndarray, np.ndarray]:
        """The obstacles in the two flat arrays the kernels take."""
        return self.obstacles.packed
