"""Reinforcement-learning environments (optional extra ``encircle[rl]``).

- :func:`parallel_env` / :class:`EncircleParallelEnv`: PettingZoo ``ParallelEnv``, any
  subset of the robots learning (:mod:`.parallel`);
- :class:`EvaderEnv`: Gymnasium, one learning evader against OA-ECBVC pursuers,
  registered as ``encircle/Evader-v0`` (:mod:`.gym_evader`);
- :class:`PursuitGame`: the rules both adapt (:mod:`.game`), with the observation,
  action and reward reference.
"""

from __future__ import annotations

import gymnasium

from .game import EVADER, EnvConfig, PursuitGame, Rewards, robot_names
from .gym_evader import EvaderEnv
from .parallel import EncircleParallelEnv, parallel_env

__all__ = [
    "EVADER",
    "EncircleParallelEnv",
    "EnvConfig",
    "EvaderEnv",
    "PursuitGame",
    "Rewards",
    "parallel_env",
    "robot_names",
]

EVADER_ENV_ID = "encircle/Evader-v0"

if EVADER_ENV_ID not in gymnasium.registry:
    gymnasium.register(id=EVADER_ENV_ID, entry_point="encircle.envs.gym_evader:EvaderEnv")
