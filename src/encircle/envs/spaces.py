"""The spaces of the environments, raw or normalised to [-1, 1] (``EnvConfig.normalize``).

One place for what every adapter (single, vector, batched) shows a learner:

=====================  ===============================  ================================
what                   raw                              ``normalize=True``
=====================  ===============================  ================================
action of robot a      Box(−v_max, v_max, (2,)) [m/s]   Box(−1, 1, (2,)); velocity a·v_max
observation            Box(low, high) of                Box(−1, 1); x ↦ (2x − high − low)
                       ``PursuitGame.observation_bounds``  / (high − low), clipped
global state           Box of ``state_bounds``          the same map on its bounds
=====================  ===============================  ================================
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

from .game import PursuitGame

__all__ = ["Scaling"]


class _Affine:
    """x ↦ (2x − high − low) / (high − low) for a Box's finite bounds (float32 out)."""

    def __init__(self, low: np.ndarray, high: np.ndarray):
        self.mid = (low.astype(np.float64) + high) / 2.0
        self.half = (high.astype(np.float64) - low) / 2.0

    def __call__(self, x: np.ndarray) -> np.ndarray:
        return np.clip((x - self.mid) / self.half, -1.0, 1.0).astype(np.float32)


class Scaling:
    """The spaces of a game's robots and the maps from the learners' side to the game's.

    normalize : ``EnvConfig.normalize`` of the game's config.
    """

    def __init__(self, game: PursuitGame):
        self.normalize = game.config.normalize
        sc = game.scenario
        speeds = (sc.pursuers.max_speed, sc.evader.max_speed)
        self.speeds = {name: speeds[name.startswith("evader_")] for name in game.names}
        self._obs_bounds = game.observation_bounds()
        self._state_bounds = game.state_bounds()
        self._obs = _Affine(*self._obs_bounds)
        self._state = _Affine(*self._state_bounds)

    def observation_space(self) -> spaces.Box:
        """One robot's observation space (every robot's is the same)."""
        if self.normalize:
            return spaces.Box(-1.0, 1.0, shape=self._obs_bounds[0].shape, dtype=np.float32)
        return spaces.Box(*self._obs_bounds, dtype=np.float32)

    def state_space(self) -> spaces.Box:
        """The global state's space."""
        if self.normalize:
            return spaces.Box(-1.0, 1.0, shape=self._state_bounds[0].shape, dtype=np.float32)
        return spaces.Box(*self._state_bounds, dtype=np.float32)

    def action_space(self, name: str) -> spaces.Box:
        """Robot ``name``'s action space."""
        v = 1.0 if self.normalize else self.speeds[name]
        return spaces.Box(-v, v, shape=(2,), dtype=np.float32)

    def observation(self, raw: np.ndarray) -> np.ndarray:
        """Observations (any leading shape) as the learners see them."""
        return self._obs(raw) if self.normalize else raw

    def state(self, raw: np.ndarray) -> np.ndarray:
        """Global states (any leading shape) as the learners see them."""
        return self._state(raw) if self.normalize else raw

    def scale(self, names) -> np.ndarray:
        """(len(names),) the factor from action to velocity [m/s] of each named robot."""
        return np.array([self.speeds[n] if self.normalize else 1.0 for n in names])

    def velocity(self, name: str, action) -> np.ndarray:
        """Robot ``name``'s action as a velocity [m/s] (float64, shape (2,))."""
        v = np.asarray(action, dtype=np.float64).reshape(2)
        return v * self.speeds[name] if self.normalize else v
