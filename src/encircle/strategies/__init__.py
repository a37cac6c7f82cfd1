"""Where to go: pursuer and evader strategies, registered by name."""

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
from . import evaders, oa_ecbvc  # noqa: E402,F401  (register the built-ins)
from . import am, greedy, oavc, sh  # noqa: E402,F401  (the baselines, ALGORITHM.md §6)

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
