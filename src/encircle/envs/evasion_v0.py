"""Evasion: the evaders learn against the pursuer team, in PettingZoo's module convention.

>>> from encircle.envs import evasion_v0
>>> env = evasion_v0.parallel_env(scenario="forest")
>>> env.possible_agents, env.metadata["name"]
(['evader_0'], 'evasion_v0')

The agents are the evaders: ``evader_0`` (with several evaders, ``evader_0`` …
``evader_{m-1}``, each observing and rewarded for itself); the pursuers follow ``config.pursuers`` (the scenario's,
else ``oa-ecbvc``). ``metadata["name"]`` is ``evasion_v0``. Observations, actions and
rewards: :mod:`encircle.envs.game`; the env:
:class:`~encircle.envs.parallel.EncircleParallelEnv`. Its single-agent Gymnasium form is
``encircle/Evader-v0``.
"""

from __future__ import annotations

from pettingzoo import AECEnv

from ..world.scenario import Scenario
from .game import EnvConfig, evader_names
from .parallel import EncircleParallelEnv, standard_aec, unwrapped_aec

__all__ = ["env", "parallel_env", "raw_env"]


def parallel_env(
    scenario: Scenario | str = "forest", config: EnvConfig | None = None, render_mode: str | None = None
) -> EncircleParallelEnv:
    """The ParallelEnv whose agents are the evaders.

    Parameters
    ----------
    scenario : a built-in scenario's name, a scenario file, or a :class:`~encircle.Scenario`.
    config : :class:`~encircle.envs.EnvConfig` (None: the defaults).
    render_mode : None or ``"rgb_array"`` ((H, W, 3) uint8 frames).
    """
    return EncircleParallelEnv(scenario, evader_names(scenario, config), config, render_mode)


def raw_env(
    scenario: Scenario | str = "forest", config: EnvConfig | None = None, render_mode: str | None = None
) -> AECEnv:
    """The AEC form of :func:`parallel_env` (same parameters), unwrapped."""
    return unwrapped_aec(parallel_env(scenario, config, render_mode))


def env(scenario: Scenario | str = "forest", config: EnvConfig | None = None, render_mode: str | None = None) -> AECEnv:
    """The AEC form of :func:`parallel_env` (same parameters) in PettingZoo's standard
    wrappers: out-of-bounds actions clipped, calls in the right order."""
    return standard_aec(parallel_env(scenario, config, render_mode))
