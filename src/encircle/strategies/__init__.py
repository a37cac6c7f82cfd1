"""Where to go: pursuer and evader strategies, registered by name.

The registry lists every built-in from :mod:`encircle.strategies.catalogue` without
importing its kernels; a strategy's module is imported when it is first made. Each
name here is imported from its module on first use (PEP 562).
"""

import typing as _typing

from ..lazy import lazy_names as _lazy_names

#: Each public name and the module that defines it.
_SOURCES = {
    "STRATEGIES": "encircle.strategies.base",
    "Observation": "encircle.core",
    "Plan": "encircle.core",
    "Scene": "encircle.world.scene",
    "Strategy": "encircle.strategies.base",
    "StrategyInfo": "encircle.strategies.base",
    "make_strategy": "encircle.strategies.base",
    "register": "encircle.strategies.base",
    "strategy_names": "encircle.strategies.base",
}

__all__ = sorted(_SOURCES)

if _typing.TYPE_CHECKING:  # the same names, for type checkers and editors
    from ..core import Observation, Plan  # noqa: F401
    from ..world.scene import Scene  # noqa: F401
    from .base import STRATEGIES, Strategy, StrategyInfo, make_strategy, register, strategy_names  # noqa: F401


__getattr__, __dir__ = _lazy_names(__name__, _SOURCES)
