"""A Gymnasium environment: one agent drives the whole pursuer team against a strategy evader.

Registered as ``encircle/Pursuit-v0`` (importing :mod:`encircle.envs` registers it)::

    import gymnasium, encircle.envs
    env = gymnasium.make("encircle/Pursuit-v0", scenario="fig5")

The team's action is every pursuer's velocity, shape (n, 2) [m/s] (or [-1, 1] with
``EnvConfig(normalize=True)``); its observation is every pursuer's observation, stacked
(n, size), in the layout of :mod:`encircle.envs.game`. The evader follows
``config.evader`` (the scenario's, else ``voronoi-centroid``). The team's reward is the
mean of the pursuers' rewards (:func:`team_reward`): with the defaults, +capture on a
capture, −escape on an escape, −step every step, less collision/n for each rejected
move. ``state()`` and ``state_space`` as in :class:`~encircle.envs.gym_evader.EvaderEnv`;
the vector form is :class:`encircle.envs.vector.PursuitVectorEnv`.
"""

from __future__ import annotations

from typing import ClassVar

import gymnasium
import numpy as np
from gymnasium import spaces

from ..errors import InputError
from .game import EnvConfig, PursuitGame, pursuer_names
from .gym_evader import check_render_mode
from .render import RenderedGame
from .spaces import Scaling

__all__ = ["PursuitEnv", "team_reward", "team_spaces"]


def team_reward(rewards: np.ndarray) -> np.ndarray:
    """The team's reward: the mean over the last axis (the pursuers) of their rewards."""
    rewards = np.asarray(rewards, dtype=np.float64)
    return rewards.sum(axis=-1) / rewards.shape[-1]


def team_spaces(scaling: Scaling, pursuers: list[str]) -> tuple[spaces.Box, spaces.Box]:
    """(observation, action) spaces of the team: the pursuers' spaces stacked."""
    one = scaling.observation_space()
    n = len(pursuers)
    obs = spaces.Box(np.tile(one.low, (n, 1)), np.tile(one.high, (n, 1)), dtype=np.float32)
    act = [scaling.action_space(p) for p in pursuers]
    action = spaces.Box(np.stack([a.low for a in act]), np.stack([a.high for a in act]), dtype=np.float32)
    return obs, action


class PursuitEnv(RenderedGame, gymnasium.Env):
    """The pursuer team learns as one agent; the evader follows ``config.evader``."""

    metadata: ClassVar[dict] = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(self, scenario="forest", config: EnvConfig | None = None, render_mode: str | None = None):
        check_render_mode(render_mode)
        self.pursuers = pursuer_names(scenario, config)
        self.game = PursuitGame(scenario, self.pursuers, config)
        self.render_mode = render_mode
        self.scaling = Scaling(self.game)
        self.observation_space, self.action_space = team_spaces(self.scaling, self.pursuers)
        self.state_space = self.scaling.state_space()
        self._renderer = None

    def _observe(self) -> np.ndarray:
        return self.scaling.observation(np.stack([self.game.observation(p) for p in self.pursuers]))

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        episode_seed = int(seed) if seed is not None else int(self.np_random.integers(2**31))
        self.game.reset(episode_seed)
        return self._observe(), {}

    def state(self) -> np.ndarray:
        """The global state (after :meth:`reset`; layout in :mod:`encircle.envs.game`)."""
        return self.scaling.state(self.game.state())

    def step(self, action):
        action = np.asarray(action)
        n = len(self.pursuers)
        if action.shape != (n, 2):
            raise InputError(f"action: expected shape ({n}, 2) (one velocity per pursuer), got {action.shape}")
        rewards = self.game.step({p: self.scaling.velocity(p, action[i]) for i, p in enumerate(self.pursuers)})
        reward = float(team_reward(np.array([rewards[p] for p in self.pursuers])))
        outcome = self.game.outcome
        info = {"outcome": outcome, "collision": np.array([self.game.rejected[p] for p in self.pursuers])}
        return self._observe(), reward, outcome in ("captured", "escaped"), outcome == "timeout", info
