"""A PettingZoo ``ParallelEnv`` over :class:`~encircle.envs.game.PursuitGame`.

>>> from encircle.envs import parallel_env
>>> env = parallel_env("forest", learners=["pursuer_0", "evader_0"])   # doctest: +SKIP
>>> observations, infos = env.reset(seed=0)                             # doctest: +SKIP

The agents are the learners only (``possible_agents``); the other robots are part of the
environment and follow their strategies. The task the learners make is the env's name,
``metadata["name"]``, and the module that builds it in PettingZoo's convention
(:func:`task_name`): ``evasion_v0`` (the evader learns), ``pursuit_v0`` (the pursuer
team learns) or ``pursuit_evasion_v0`` (any other subset). Observations, actions and rewards are
documented in :mod:`encircle.envs.game`. ``reset(seed=s)`` fixes the episode (the
scenario's random layout and every strategy's generator, as ``simulate(seed=s)``);
``reset()`` without a seed draws the next episode's seed from a generator seeded by the
last given seed (fresh entropy before any).

``state()`` is the global state for centralised critics (every position and velocity,
d_e, the time left, the obstacles; layout in :mod:`encircle.envs.game`), in
``state_space``. With ``EnvConfig(normalize=True)`` actions, observations and the state
are in [-1, 1] (:mod:`encircle.envs.spaces`).
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np
from gymnasium import spaces
from pettingzoo import AECEnv, ParallelEnv
from pettingzoo.utils import wrappers
from pettingzoo.utils.conversions import parallel_to_aec_wrapper

from .game import EVADER, EnvConfig, PursuitGame
from .render import RenderedGame
from .spaces import Scaling

__all__ = ["EncircleParallelEnv", "parallel_env", "standard_aec", "task_name", "unwrapped_aec"]


def task_name(learners, names) -> str:
    """The task ``learners`` make among robots ``names`` (pursuers, then the evaders): the
    name of its PettingZoo module, ``evasion_v0`` (every evader), ``pursuit_v0`` (every
    pursuer) or ``pursuit_evasion_v0`` (any other subset)."""
    learning = set(learners)
    pursuers = {name for name in names if name.startswith("pursuer_")}
    if learning == set(names) - pursuers:
        return "evasion_v0"
    if learning == pursuers:
        return "pursuit_v0"
    return "pursuit_evasion_v0"


class EncircleParallelEnv(RenderedGame, ParallelEnv):
    """Pursuers and evaders; the ``learners`` act, everyone else follows its strategy.
    ``metadata["name"]`` is the task's (:func:`task_name`). An evader agent that leaves the
    game (captured or escaped) while it goes on is terminated and leaves ``agents``; the
    others play on until the episode ends (:mod:`encircle.envs.game`)."""

    metadata: ClassVar[dict] = {
        "name": "pursuit_evasion_v0",
        "render_modes": ["rgb_array"],
        "render_fps": 10,
        "is_parallelizable": True,
    }

    def __init__(
        self, scenario="forest", learners=(EVADER,), config: EnvConfig | None = None, render_mode: str | None = None
    ):
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode: expected None or 'rgb_array', got {render_mode!r}")
        self.game = PursuitGame(scenario, learners, config)
        self.possible_agents = list(self.game.learners)
        self.metadata = {**type(self).metadata, "name": task_name(self.game.learners, self.game.names)}
        self.agents: list[str] = []
        self.render_mode = render_mode
        self._seeds = np.random.default_rng()
        self._renderer = None
        self.scaling = Scaling(self.game)
        self._observation_space = {a: self.scaling.observation_space() for a in self.possible_agents}
        self._action_space: dict[str, spaces.Box] = {a: self.scaling.action_space(a) for a in self.possible_agents}
        self.state_space = self.scaling.state_space()

    def observation_space(self, agent):
        return self._observation_space[agent]  # the same object every call (seeding)

    def action_space(self, agent):
        return self._action_space[agent]

    def reset(self, seed: int | None = None, options: dict | None = None):
        if seed is not None:
            self._seeds = np.random.default_rng(seed)
            episode_seed = int(seed)
        else:
            episode_seed = int(self._seeds.integers(2**31))
        self.game.reset(episode_seed)
        self.agents = list(self.possible_agents)
        observations = {a: self._observe(a) for a in self.agents}
        return observations, {a: {} for a in self.agents}

    def _observe(self, agent: str) -> np.ndarray:
        return self.scaling.observation(self.game.observation(agent))

    def state(self) -> np.ndarray:
        """The global state (after :meth:`reset`; layout in :mod:`encircle.envs.game`)."""
        return self.scaling.state(self.game.state())

    def step(self, actions):
        game, scaling = self.game, self.scaling
        step = game.step(
            {a: scaling.velocity(a, actions[a]) for a in self.agents if a in actions}
            | {a: np.zeros(2) for a in game.learners if a not in actions or a not in self.agents}
        )
        rewards = {a: step[a] for a in self.agents}
        terminated = game.outcome in ("captured", "escaped")
        truncated = game.outcome == "timeout"
        observations = {a: self._observe(a) for a in self.agents}
        terminations = dict.fromkeys(self.agents, terminated)
        if game.m > 1 and not terminated:  # an evader agent out of the game is done
            in_game = game.in_game
            for a in self.agents:
                if a.startswith("evader_") and not in_game[game.names.index(a) - game.n]:
                    terminations[a] = True
        truncations = dict.fromkeys(self.agents, truncated)
        infos = {a: {"outcome": game.outcome, "collision": game.rejected[a]} for a in self.agents}
        if game.done:
            self.agents = []
        else:
            self.agents = [a for a in self.agents if not terminations[a]]
        return observations, rewards, terminations, truncations, infos


def parallel_env(
    scenario="forest", learners=(EVADER,), config: EnvConfig | None = None, render_mode: str | None = None
) -> EncircleParallelEnv:
    """Build an :class:`EncircleParallelEnv` with any subset of the robots learning (the
    task modules :mod:`.evasion_v0`, :mod:`.pursuit_v0` and :mod:`.pursuit_evasion_v0`
    build the same env for a named task)."""
    return EncircleParallelEnv(scenario, learners, config, render_mode)


def unwrapped_aec(env: EncircleParallelEnv) -> AECEnv:
    """The AEC form of ``env`` (PettingZoo's ``parallel_to_aec_wrapper``: the agents act in
    turn, the game steps once every agent has acted): a task module's ``raw_env``."""
    return parallel_to_aec_wrapper(env)


def standard_aec(env: EncircleParallelEnv) -> AECEnv:
    """:func:`unwrapped_aec` in PettingZoo's standard wrappers (out-of-bounds actions
    clipped to the space, calls in the right order): a task module's ``env``."""
    return wrappers.OrderEnforcingWrapper(wrappers.ClipOutOfBoundsWrapper(unwrapped_aec(env)))
