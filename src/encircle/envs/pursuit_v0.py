"""Pursuit: the pursuer team learns against a strategy evader, in PettingZoo's module convention.

>>> from encircle.envs import pursuit_v0
>>> env = pursuit_v0.parallel_env(scenario="forest")
>>> env.possible_agents, env.metadata["name"]
(['pursuer_0', 'pursuer_1', ..., 'pursuer_6'], 'pursuit_v0')

The agents are every pursuer of the scenario, ``pursuer_0`` … ``pursuer_{n-1}``; the
evader follows ``config.evader`` (the scenario's, else ``voronoi-centroid``).
``metadata["name"]`` is ``pursuit_v0``. Observations, actions and rewards:
:mod:`encircle.envs.game`; the env: :class:`~encircle.envs.parallel.EncircleParallelEnv`.
The evader learning is :mod:`.evasion_v0`, any other subset :mod:`.pursuit_evasion_v0`.
"""

from __future__ import annotations

from pettingzoo import AECEnv

from ..world.scenario import Scenario
from .game import EnvConfig, pursuer_names
from .parallel import EncircleParallelEnv, standard_aec, unwrapped_aec

__all__ = ["env", "parallel_env", "raw_env"]


def parallel_env(
    scenario: Scenario | str = "forest", config: EnvConfig | None = None, render_mode: str | None = None
) -> EncircleParallelEnv:
    """The ParallelEnv whose agents are the pursuers.

    Parameters
    ----------
    scenario : a built-in scenario's name, a scenario file, or a :class:`~encircle.Scenario`.
    config : :class:`~encircle.envs.EnvConfig` (None: the defaults).
    render_mode : None or ``"rgb_array"`` ((H, W, 3) uint8 frames).
    """
    return EncircleParallelEnv(scenario, pursuer_names(scenario, config), config, render_mode)


def raw_env(
    scenario: Scenario | str = "forest", config: EnvConfig | None = None, render_mode: str | None = None
) -> AECEnv:
    """The AEC form of :func:`parallel_env` (same parameters), unwrapped."""
    return unwrapped_aec(parallel_env(scenario, config, render_mode))


def env(scenario: Scenario | str = "forest", config: EnvConfig | None = None, render_mode: str | None = None) -> AECEnv:
    """The AEC form of :func:`parallel_env` (same parameters) in PettingZoo's standard
    wrappers: out-of-bounds actions clipped, calls in the right order."""
    return standard_aec(parallel_env(scenario, config, render_mode))
