"""Where to go: pursuer and evader strategies, registered by name."""

from ..core import Observation, Plan
from ..world.scene import Scene
from . import am, blockade, evaders, greedy, oa_ecbvc, oavc, sh, smart_evaders  # noqa: F401  (register the built-ins and the §6 baselines)
from .base import (
    STRATEGIES,
    Strategy,
    StrategyInfo,
    make_strategy,
    register,
    strategy_names,
)

__all__ = [
    "STRATEGIES",
    "Observation",
    "Plan",
    "Scene",
    "Strategy",
    "StrategyInfo",
    "make_strategy",
    "register",
    "strategy_names",
]
