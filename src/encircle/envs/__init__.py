"""Reinforcement-learning environments (optional extra ``encircle[rl]``).

- PettingZoo's module convention, one module per task, each with ``env()``,
  ``raw_env()`` (AEC) and ``parallel_env()``: :mod:`.evasion_v0` (the evader learns),
  :mod:`.pursuit_v0` (the pursuers learn), :mod:`.pursuit_evasion_v0` (any subset);
- :func:`parallel_env` / :class:`EncircleParallelEnv`: the PettingZoo ``ParallelEnv``
  they build, any subset of the robots learning (:mod:`.parallel`);
- :class:`EvaderEnv`: Gymnasium, one learning evader against OA-ECBVC pursuers,
  registered as ``encircle/Evader-v0`` (:mod:`.gym_evader`);
- :class:`PursuitEnv`: Gymnasium, one agent drives the pursuer team against a strategy
  evader, registered as ``encircle/Pursuit-v0`` (:mod:`.gym_pursuit`);
- :class:`EvaderVectorEnv`, :class:`PursuitVectorEnv` (``gymnasium.make_vec`` of the two
  ids) and :class:`BatchedParallelEnv`: B sub-environments with autoreset (:mod:`.vector`);
- :class:`PursuitGame`: the rules all adapt (:mod:`.game`), with the observation,
  action, reward and state reference.

Importing this package registers the two Gymnasium ids. Gymnasium 1.x loads no
plug-ins (its entry-point discovery was removed in 1.0), so in a fresh interpreter name
the module in the id, ``gymnasium.make("encircle.envs:encircle/Pursuit-v0")``, which
imports it, or ``import encircle.envs`` first.
"""

from __future__ import annotations

import gymnasium

from .game import EVADER, EnvConfig, PursuitGame, Rewards, robot_names
from .gym_evader import EvaderEnv
from .gym_pursuit import PursuitEnv
from .parallel import EncircleParallelEnv, parallel_env
from .vector import BatchedParallelEnv, EvaderVectorEnv, PursuitVectorEnv

__all__ = [
    "EVADER",
    "BatchedParallelEnv",
    "EncircleParallelEnv",
    "EnvConfig",
    "EvaderEnv",
    "EvaderVectorEnv",
    "PursuitEnv",
    "PursuitGame",
    "PursuitVectorEnv",
    "Rewards",
    "parallel_env",
    "robot_names",
]

EVADER_ENV_ID = "encircle/Evader-v0"
PURSUIT_ENV_ID = "encircle/Pursuit-v0"

for _id, _single, _vector in (
    (EVADER_ENV_ID, "gym_evader:EvaderEnv", "vector:EvaderVectorEnv"),
    (PURSUIT_ENV_ID, "gym_pursuit:PursuitEnv", "vector:PursuitVectorEnv"),
):
    if _id not in gymnasium.registry:
        gymnasium.register(
            id=_id, entry_point=f"encircle.envs.{_single}", vector_entry_point=f"encircle.envs.{_vector}"
        )
