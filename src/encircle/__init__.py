"""encircle: cooperative multi-robot pursuit–evasion with OA-ECBVC.

The public API: :func:`simulate` a trial, :func:`load_scenario` by name or file,
:func:`oa_ecbvc_cells` for your own robot stack (with
:func:`pack_obstacles` to pack its obstacles once), and the strategy registry.
"""

from . import learned  # noqa: F401  (registers the "policy" evader: a trained policy, extra train)
from .cells import oa_ecbvc_cells
from .core import Observation, Plan
from .errors import InputError
from .geometry.obstacles import ObstacleSet, pack_obstacles
from .metrics import Metrics, compute_metrics
from .sim import Result, Trajectory, load_trajectory, simulate
from .strategies import Strategy, make_strategy, register, strategy_names
from .world import Box, Scenario, Team, builtin_scenario, load_scenario, scenario_from_dict
from .world.scene import Scene

__version__ = "0.1.0"

__all__ = [
    "Box",
    "InputError",
    "Metrics",
    "Observation",
    "ObstacleSet",
    "Plan",
    "Result",
    "Scenario",
    "Scene",
    "Strategy",
    "Team",
    "Trajectory",
    "builtin_scenario",
    "compute_metrics",
    "load_scenario",
    "load_trajectory",
    "make_strategy",
    "oa_ecbvc_cells",
    "pack_obstacles",
    "register",
    "scenario_from_dict",
    "simulate",
    "strategy_names",
]
