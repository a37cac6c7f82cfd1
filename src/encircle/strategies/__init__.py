"""Where to go: pursuer and evader strategies, registered by name.

The registry lists every built-in from :mod:`encircle.strategies.catalogue` without
importing its kernels; a strategy's module is imported when it is first made. Each
name here is imported from its module on first use (PEP 562).
"""

import importlib as _importlib
import typing as _typing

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


def __getattr__(name: str) -> object:
    if name not in _SOURCES:
        raise AttributeError(f"module 'encircle.strategies' has no attribute {name!r}")
    value = getattr(_importlib.import_module(_SOURCES[name]), name)
    globals()[name] = value  # once: the next look-up is a plain attribute
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
