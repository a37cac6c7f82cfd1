"""What an environment is built from besides its scenario: :class:`EnvConfig`, and the
robots' names.

Robots are named ``pursuer_0`` … ``pursuer_{n-1}``, then ``evader_0`` … ``evader_{m-1}``
(:func:`robot_names`); ``EVADER`` is the first evader, the only one in the paper's game.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from ..errors import InputError
from ..world.loader import load_scenario
from ..world.scenario import Scenario
from .rewards import Rewards

__all__ = [
    "EVADER",
    "EnvConfig",
    "checked_config",
    "episode_scenario",
    "evader_names",
    "pursuer_names",
    "robot_names",
]

#: The first evader, the only one in a game of one evader (and the learner of ``Evader-v0``).
EVADER = "evader_0"


@dataclass(frozen=True)
class EnvConfig:
    """Everything about an environment but the scenario and the learners.

    pursuers, evader : strategy names of the non-learning robots (default the
    scenario's, else ``oa-ecbvc`` / ``voronoi-centroid``); pursuer_params,
    evader_params : their parameters; scenario_params : parameters of a built-in
    scenario (``obstacles`` of ``fig5``); max_time : episode length [s] (default the
    scenario's); dynamics : a name in ``encircle.control.MOVERS`` (default the
    scenario's); safe_actions : project learners' moves into their safe sets;
    obstacle_slots : how many nearest obstacles each observation lists; normalize :
    actions and observations in [-1, 1] (an action a means the velocity a·v_max; an
    observation entry x becomes (2x − high − low) / (high − low) for its space's
    bounds); state_obstacles, state_vertices : the obstacle slots M and vertices per
    slot K of :meth:`PursuitGame.state` (defaults: the scenario's obstacle count at
    seed 0; the built-in generator's largest polygon, 6, or more if the scenario has more).
    """

    pursuers: str | None = None
    evader: str | None = None
    pursuer_params: dict[str, Any] = field(default_factory=dict)
    evader_params: dict[str, Any] = field(default_factory=dict)
    scenario_params: dict[str, Any] = field(default_factory=dict)
    max_time: float | None = None
    dynamics: str | None = None
    safe_actions: bool = False
    obstacle_slots: int = 4
    rewards: Rewards = Rewards()  # noqa: RUF009 (a frozen dataclass: immutable)
    normalize: bool = False
    state_obstacles: int | None = None
    state_vertices: int | None = None

    def __post_init__(self):
        for name in ("obstacle_slots", "state_obstacles", "state_vertices"):
            value = getattr(self, name)
            if value is None and name != "obstacle_slots":
                continue
            if isinstance(value, bool) or not (isinstance(value, int) and value >= 0):
                raise InputError(f"{name}: expected a non-negative integer, got {value!r}")
        if not isinstance(self.normalize, bool):
            raise InputError(f"normalize: expected true or false, got {self.normalize!r}")
        if not isinstance(self.rewards, Rewards):
            raise InputError(f"rewards: expected encircle.envs.Rewards, got {type(self.rewards).__name__}")
        if self.max_time is not None and not self.max_time > 0:
            raise InputError(f"max_time: must be positive, got {self.max_time}")


def robot_names(n_pursuers: int, n_evaders: int = 1) -> list[str]:
    """``pursuer_0`` … ``pursuer_{n-1}``, then ``evader_0`` … ``evader_{m-1}``."""
    return [f"pursuer_{i}" for i in range(n_pursuers)] + [f"evader_{k}" for k in range(n_evaders)]


def episode_scenario(spec: Scenario | str, config: EnvConfig, seed: int) -> Scenario:
    """The scenario of the episode seeded ``seed``: ``spec`` itself, or the built-in name
    or file ``spec`` loaded with ``seed`` and ``config.scenario_params``."""
    if isinstance(spec, Scenario):
        return spec
    return load_scenario(spec, seed=seed, **config.scenario_params)


def checked_config(config: EnvConfig | None) -> EnvConfig:
    """``config``, or the defaults for None; anything else is an :class:`InputError`."""
    if config is None:
        return EnvConfig()
    if not isinstance(config, EnvConfig):
        raise InputError(f"config: expected an EnvConfig or None, got {type(config).__name__} {config!r}")
    return config


def pursuer_names(scenario: Scenario | str = "forest", config: EnvConfig | None = None) -> list[str]:
    """``pursuer_0`` … ``pursuer_{n-1}`` of ``scenario`` (its episode of seed 0)."""
    sc = episode_scenario(scenario, checked_config(config), 0)
    return robot_names(sc.pursuers.size, 0)


def evader_names(scenario: Scenario | str = "forest", config: EnvConfig | None = None) -> list[str]:
    """``evader_0`` … ``evader_{m-1}`` of ``scenario`` (its episode of seed 0)."""
    sc = episode_scenario(scenario, checked_config(config), 0)
    return robot_names(0, sc.evader.size)
