"""A Gymnasium environment: one learning evader against a team of OA-ECBVC pursuers.

Registered as ``encircle/Evader-v0`` (importing :mod:`encircle.envs` registers it)::

    import gymnasium, encircle.envs
    env = gymnasium.make("encircle/Evader-v0", scenario="fig5")

Can a learned evader beat the method? Observation, action and reward of the evader
are documented in :mod:`encircle.envs.game`; ``reset(seed=s)`` fixes the episode (the
scenario's layout and the pursuers' generator, as ``simulate(seed=s)``).
"""

from __future__ import annotations

from typing import ClassVar

import gymnasium
import numpy as np
from gymnasium import spaces

from .game import EVADER, EnvConfig, PursuitGame
from .render import RenderedGame

__all__ = ["EvaderEnv"]


class EvaderEnv(RenderedGame, gymnasium.Env):
    """The evader learns; the pursuers follow ``config.pursuers`` (OA-ECBVC by default)."""

    metadata: ClassVar[dict] = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(self, scenario="forest", config: EnvConfig | None = None, render_mode: str | None = None):
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode: expected None or 'rgb_array', got {render_mode!r}")
        self.game = PursuitGame(scenario, (EVADER,), config)
        self.render_mode = render_mode
        low, high = self.game.observation_bounds()
        self.observation_space = spaces.Box(low, high, dtype=np.float32)
        vmax = self.game.scenario.evader.max_speed
        self.action_space = spaces.Box(-vmax, vmax, shape=(2,), dtype=np.float32)
        self._renderer = None

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        episode_seed = int(seed) if seed is not None else int(self.np_random.integers(2**31))
        self.game.reset(episode_seed)
        return self.game.observation(EVADER), {}

    def step(self, action):
        reward = self.game.step({EVADER: action})[EVADER]
        outcome = self.game.outcome
        info = {"outcome": outcome, "collision": self.game.rejected[EVADER]}
        return self.game.observation(EVADER), reward, outcome in ("captured", "escaped"), outcome == "timeout", info
