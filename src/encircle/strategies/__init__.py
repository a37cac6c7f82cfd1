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
