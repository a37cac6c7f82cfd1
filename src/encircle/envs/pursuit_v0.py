"""The pursuit–evasion game in PettingZoo's module convention.

>>> from encircle.envs import pursuit_v0
>>> env = pursuit_v0.parallel_env(scenario="forest", learners=["pursuer_0", "evader_0"])  # doctest: +SKIP
>>> aec = pursuit_v0.env(scenario="forest")                                             # doctest: +SKIP

- :func:`parallel_env`: the :class:`~encircle.envs.parallel.EncircleParallelEnv`;
- :func:`raw_env`: its AEC form (``pettingzoo.utils.conversions.parallel_to_aec_wrapper``:
  the agents act in turn, the game steps once every agent has acted);
- :func:`env`: the AEC form in PettingZoo's standard wrappers (out-of-bounds actions
  clipped to the space, calls in the right order).

Arguments as :class:`~encircle.envs.parallel.EncircleParallelEnv`: scenario, learners,
config, render_mode.
"""

from __future__ import annotations

from pettingzoo.utils import wrappers
from pettingzoo.utils.conversions import parallel_to_aec_wrapper

from .parallel import EncircleParallelEnv
from .parallel import parallel_env as _parallel_env

__all__ = ["env", "parallel_env", "raw_env"]


def parallel_env(*args, **kwargs) -> EncircleParallelEnv:
    """The ParallelEnv (arguments of :class:`~encircle.envs.parallel.EncircleParallelEnv`)."""
    return _parallel_env(*args, **kwargs)


def raw_env(*args, **kwargs):
    """The AEC environment, unwrapped."""
    return parallel_to_aec_wrapper(parallel_env(*args, **kwargs))


def env(*args, **kwargs):
    """The AEC environment in PettingZoo's standard wrappers."""
    return wrappers.OrderEnforcingWrapper(wrappers.ClipOutOfBoundsWrapper(raw_env(*args, **kwargs)))
