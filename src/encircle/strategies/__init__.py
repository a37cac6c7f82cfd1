"""Where to go: pursuer and evader strategies, registered by name."""

from . import am, evaders, greedy, oa_ecbvc, oavc, sh  # noqa: F401  (register the built-ins and the §6 baselines)
from .base import (
    STRATEGIES,
    Observation,
    Plan,
    Scene,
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
