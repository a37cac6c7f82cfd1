"""A Gymnasium environment: one learning evader against a team of OA-ECBVC pursuers.

Registered as ``encircle/Evader-v0`` (importing :mod:`encircle.envs` registers it)::

    import gymnasium, encircle.envs
    env = gymnasium.make("encircle/Evader-v0", scenario="fig5")

Can a learned evader beat the method? Observation, action and reward of the evader
are documented in :mod:`encircle.envs.game`; ``reset(seed=s)`` fixes the episode (the
scenario's layout and the pursuers' generator, as ``simulate(seed=s)``). ``state()``
and ``state_space``: the global state (:mod:`encircle.envs.game`); with
``EnvConfig(normalize=True)`` the spaces are [-1, 1] (:mod:`encircle.envs.spaces`).
Its vector form is :class:`encircle.envs.vector.EvaderVectorEnv`.

With several evaders (``evaders:``, docs/multi.md) ``evader_0`` learns and the other
evaders follow ``config.evader``; the episode ends when the game does (the scenario's
``end:`` rule) or when ``evader_0`` leaves it (captured: terminated with −capture;
escaped: +escape), since nothing it does can matter after that. Under a ``sensing`` key
it observes from its own view (the layout's knowledge block, :mod:`encircle.envs.game`).
"""

from __future__ import annotations

from typing import ClassVar

import gymnasium
import numpy as np

from .game import EVADER, EnvConfig, PursuitGame
from .render import RenderedGame
from .spaces import Scaling

__all__ = ["EvaderEnv", "check_render_mode"]


def check_render_mode(render_mode) -> None:
    if render_mode not in (None, "rgb_array"):
        raise ValueError(f"render_mode: expected None or 'rgb_array', got {render_mode!r}")


class EvaderEnv(RenderedGame, gymnasium.Env):
    """``evader_0`` learns; the pursuers follow ``config.pursuers`` (OA-ECBVC by default),
    any other evader ``config.evader``."""

    metadata: ClassVar[dict] = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(self, scenario="forest", config: EnvConfig | None = None, render_mode: str | None = None):
        check_render_mode(render_mode)
        self.game = PursuitGame(scenario, (EVADER,), config)
        self.render_mode = render_mode
        self.scaling = Scaling(self.game)
        self.observation_space = self.scaling.observation_space()
        self.action_space = self.scaling.action_space(EVADER)
        self.state_space = self.scaling.state_space()
        self._renderer = None

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        episode_seed = int(seed) if seed is not None else int(self.np_random.integers(2**31))
        self.game.reset(episode_seed)
        return self.scaling.observation(self.game.observation(EVADER)), {}

    def state(self) -> np.ndarray:
        """The global state (after :meth:`reset`; layout in :mod:`encircle.envs.game`)."""
        return self.scaling.state(self.game.state())

    def step(self, action):
        reward = self.game.step({EVADER: self.scaling.velocity(EVADER, action)})[EVADER]
        outcome = self.game.outcome
        info = {"outcome": outcome, "collision": self.game.rejected[EVADER]}
        obs = self.scaling.observation(self.game.observation(EVADER))
        return obs, reward, outcome in ("captured", "escaped"), outcome == "timeout", info
