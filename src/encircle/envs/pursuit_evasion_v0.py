"""Pursuit–evasion with any robots learning, in PettingZoo's module convention.

>>> from encircle.envs import pursuit_evasion_v0
>>> env = pursuit_evasion_v0.parallel_env("forest", learners=["pursuer_0", "evader_0"])  # doctest: +SKIP

``learners`` names the learning robots (default: every robot, both sides); the others
follow their side's strategy (``config.pursuers``, ``config.evader``).
``metadata["name"]`` is the task the learners make: ``pursuit_evasion_v0``, or
``pursuit_v0`` / ``evasion_v0`` when they are exactly those modules' agents (the same
env as theirs). Observations, actions and rewards: :mod:`encircle.envs.game`.
"""

from __future__ import annotations

from collections.abc import Sequence

from pettingzoo import AECEnv

from ..world.scenario import Scenario
from .game import EnvConfig, evader_names, pursuer_names
from .parallel import EncircleParallelEnv, standard_aec, unwrapped_aec

__all__ = ["env", "parallel_env", "raw_env"]


def parallel_env(
    scenario: Scenario | str = "forest",
    learners: Sequence[str] | None = None,
    config: EnvConfig | None = None,
    render_mode: str | None = None,
) -> EncircleParallelEnv:
    """The ParallelEnv whose agents are ``learners``.

    Parameters
    ----------
    scenario : a built-in scenario's name, a scenario file, or a :class:`~encircle.Scenario`.
    learners : names among ``pursuer_0`` … ``pursuer_{n-1}``, ``evader_0`` … ``evader_{m-1}``
        (None: all of them).
    config : :class:`~encircle.envs.EnvConfig` (None: the defaults).
    render_mode : None or ``"rgb_array"`` ((H, W, 3) uint8 frames).
    """
    if learners is None:
        learners = [*pursuer_names(scenario, config), *evader_names(scenario, config)]
    return EncircleParallelEnv(scenario, learners, config, render_mode)


def raw_env(
    scenario: Scenario | str = "forest",
    learners: Sequence[str] | None = None,
    config: EnvConfig | None = None,
    render_mode: str | None = None,
) -> AECEnv:
    """The AEC form of :func:`parallel_env` (same parameters), unwrapped."""
    return unwrapped_aec(parallel_env(scenario, learners, config, render_mode))


def env(
    scenario: Scenario | str = "forest",
    learners: Sequence[str] | None = None,
    config: EnvConfig | None = None,
    render_mode: str | None = None,
) -> AECEnv:
    """The AEC form of :func:`parallel_env` (same parameters) in PettingZoo's standard
    wrappers: out-of-bounds actions clipped, calls in the right order."""
    return standard_aec(parallel_env(scenario, learners, config, render_mode))
