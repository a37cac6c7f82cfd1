"""encircle: cooperative multi-robot pursuit–evasion with OA-ECBVC.

The public API: :func:`simulate` a trial, :func:`load_scenario` by name or file,
:func:`oa_ecbvc_cells` for your own robot stack (with
:func:`pack_obstacles` to pack its obstacles once), and the strategy registry.

Each name is imported from its module on first use (PEP 562), so ``import encircle``
costs nothing until a name is used, and the command line starts without numpy or numba.
"""

import typing as _typing

from .lazy import lazy_names as _lazy_names

__version__ = "0.1.0"

#: Each public name and the module that defines it.
_SOURCES = {
    "Box": "encircle.world",
    "InputError": "encircle.errors",
    "Metrics": "encircle.metrics",
    "Observation": "encircle.core",
    "ObstacleSet": "encircle.geometry.obstacles",
    "Plan": "encircle.core",
    "Result": "encircle.sim",
    "Scenario": "encircle.world",
    "Scene": "encircle.world.scene",
    "Strategy": "encircle.strategies",
    "Team": "encircle.world",
    "Trajectory": "encircle.sim",
    "builtin_scenario": "encircle.world",
    "compute_metrics": "encircle.metrics",
    "load_scenario": "encircle.world",
    "load_trajectory": "encircle.sim",
    "make_strategy": "encircle.strategies",
    "oa_ecbvc_cells": "encircle.cells",
    "pack_obstacles": "encircle.geometry.obstacles",
    "register": "encircle.strategies",
    "scenario_from_dict": "encircle.world",
    "simulate": "encircle.sim",
    "strategy_names": "encircle.strategies",
}

__all__ = sorted(_SOURCES)

if _typing.TYPE_CHECKING:  # the same names, for type checkers and editors
    from .cells import oa_ecbvc_cells  # noqa: F401
    from .core import Observation, Plan  # noqa: F401
    from .errors import InputError  # noqa: F401
    from .geometry.obstacles import ObstacleSet, pack_obstacles  # noqa: F401
    from .metrics import Metrics, compute_metrics  # noqa: F401
    from .sim import Result, Trajectory, load_trajectory, simulate  # noqa: F401
    from .strategies import Strategy, make_strategy, register, strategy_names  # noqa: F401
    from .world import Box, Scenario, Team, builtin_scenario, load_scenario, scenario_from_dict  # noqa: F401
    from .world.scene import Scene  # noqa: F401


__getattr__, __dir__ = _lazy_names(__name__, _SOURCES)
