"""What a strategy sees, what it returns, and the registry of strategies by name.

"Where to go" lives here: a strategy maps an :class:`Observation` to a :class:`Plan`
(goals plus, per robot, a convex safe polygon that contains the robot and its goal).
"How to move" is a controller's job (:mod:`encircle.control`): any controller that keeps
the robot inside the safe polygon inherits the collision-avoidance guarantee.

The planning contract (docs/algorithm.md, "Writing a strategy"): every robot plans from
its own view. The Observation a strategy gets is what one robot knows — with global
information the whole state, shared by every robot of the side — and the robot's move
is its own row of the Plan; :class:`encircle.sim.side.Side` gives each robot its own
planner state ("mind", :meth:`Strategy.mind`) and composes the side's plan from the
robots' rows.
"""

from __future__ import annotations

import dataclasses
import importlib
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar

from ..errors import InputError, unknown_name
from ..names import Side
from .catalogue import BUILTIN_STRATEGIES, ChaseParams, NoParams

if TYPE_CHECKING:  # the registry itself is read without numpy (the command line lists it)
    import numpy as np

    from ..core import Observation, Plan
    from ..world.scene import Scene

__all__ = [
    "STRATEGIES",
    "ChaseParams",
    "Strategy",
    "StrategyInfo",
    "builtin",
    "coerce_params",
    "make_strategy",
    "register",
    "strategy_names",
]


class Strategy:
    """Base class of a strategy. Subclasses set ``name``, ``side`` and ``Params``.

    ``reset(scene, rng)`` is called once per trial before the first ``plan``;
    ``plan(obs)`` returns a :class:`Plan` for the whole side. Any randomness must come
    from the ``rng`` given to ``reset`` (reproducibility).
    """

    name: ClassVar[str]
    side: ClassVar[Side]
    summary: ClassVar[str] = ""
    #: Plans from what one robot senses (a ``sensing`` key). Every built-in does but
    #: ``policy``, whose network was trained on every robot's position.
    limited_sensing: ClassVar[bool] = True
    #: The parameters, a frozen dataclass whose fields have defaults (the built-ins'
    #: are declared in :mod:`~encircle.strategies.catalogue`).
    Params: ClassVar[type] = NoParams

    def __init__(self, params: Any = None):
        #: The subclass's own ``Params`` instance (typed Any: each subclass has its fields).
        self.params: Any = params if params is not None else self.Params()

    def reset(self, scene: Scene, rng: np.random.Generator) -> None:
        self.scene = scene
        self.rng = rng

    def plan(self, obs: Observation) -> Plan:  # pragma: no cover - interface
        raise NotImplementedError

    def mind(self) -> Strategy:
        """A fresh planner state of this strategy: the same class and parameters, reset on
        this scene with this generator (each robot's own, or each chased evader's)."""
        other = type(self)(self.params)
        other.reset(self.scene, self.rng)
        return other

    def know(self, radii: np.ndarray, obstacles: np.ndarray, members: np.ndarray, evaders: np.ndarray) -> None:
        """What the robot this mind plans for knows, before it plans on its View: the
        ``radii`` (k,) [m] of the pursuers it knows (team indices ``members`` (k,)), the
        team indices ``evaders`` (j,) of the evaders it knows, and the packed
        ``obstacles`` it knows. Strategies that keep state over the known team extend it."""
        import numpy as np  # here: the registry is read without numpy

        self._radii = np.ascontiguousarray(radii, dtype=np.float64)
        self._obstacles = obstacles

    def regroup(self) -> None:
        """The pursuers chasing this mind's evader changed (several evaders): forget what
        was measured over the old group. Nothing by default."""


@dataclass(frozen=True)
class StrategyInfo:
    """A registered strategy: what it is called, plans for, does and takes.

    module : the module that registers its class; :attr:`factory` imports it on first use,
    so a built-in is listed (:data:`~encircle.strategies.catalogue.BUILTIN_STRATEGIES`)
    without importing its kernels.
    """

    name: str
    side: Side
    summary: str
    params_type: type
    module: str

    @property
    def factory(self) -> Callable[..., Strategy]:
        """The Strategy subclass (imported from :attr:`module` on first use)."""
        if self.name not in _CLASSES:
            importlib.import_module(self.module)
        return _CLASSES[self.name]


#: Every strategy by name: the built-ins from the catalogue, then what :func:`register`
#: and the ``encircle.strategies`` entry points add.
STRATEGIES: dict[str, StrategyInfo] = {
    spec.name: StrategyInfo(spec.name, spec.side, spec.summary, spec.params, spec.module)
    for spec in BUILTIN_STRATEGIES.values()
}
#: The class of each registered strategy whose module has been imported.
_CLASSES: dict[str, type[Strategy]] = {}


def register(cls: type[Strategy]) -> type[Strategy]:
    """Register a Strategy subclass under ``cls.name`` (usable as a class decorator).

    Names are unique across both sides; registering a name twice is an error. A
    built-in's module registers its class with :func:`builtin` instead.
    """
    info = StrategyInfo(cls.name, cls.side, cls.summary, cls.Params, cls.__module__)
    known = STRATEGIES.get(cls.name)
    # Allowed again: the same class, or the class of a built-in the catalogue declares.
    if known is not None and _CLASSES.get(cls.name) is not cls and (cls.name in _CLASSES or known != info):
        raise ValueError(f"strategy {cls.name!r} is already registered")
    STRATEGIES[cls.name] = info
    _CLASSES[cls.name] = cls
    return cls


def builtin(name: str) -> Callable[[type[Strategy]], type[Strategy]]:
    """Register the decorated class as the built-in strategy ``name``: it takes its side,
    summary and ``Params`` from :data:`~encircle.strategies.catalogue.BUILTIN_STRATEGIES`
    (the one place they are written)."""
    spec = BUILTIN_STRATEGIES[name]

    def deco(cls: type[Strategy]) -> type[Strategy]:
        if cls.__module__ != spec.module:
            raise ValueError(f"built-in strategy {name!r} is declared in {spec.module}, not {cls.__module__}")
        for attribute, value in (("name", name), ("side", spec.side), ("summary", spec.summary)):
            setattr(cls, attribute, value)
        cls.Params = spec.params
        return register(cls)

    return deco


def strategy_names(side: Side | None = None) -> list[str]:
    _load_plugins()
    return sorted(k for k, v in STRATEGIES.items() if side is None or v.side == side)


def coerce_params(params_type: type, values: dict[str, Any], where: str) -> Any:
    """Build ``params_type`` from a mapping, each value converted to its field's type
    (numbers may come as text); errors name ``where.KEY`` and suggest near keys."""
    from ..settings import check_keys  # here: the registry is read without yaml

    fields = {f.name: f for f in dataclasses.fields(params_type)}
    check_keys(values, where, fields, what="parameter")
    kwargs: dict[str, Any] = {}
    for k, v in values.items():
        default = fields[k].default
        optional = default is None or "None" in str(fields[k].type)
        kwargs[k] = None if v is None and optional else _coerce(v, default, f"{where}.{k}")
    try:
        return params_type(**kwargs)
    except InputError as e:  # the Params' own checks name the field
        raise InputError(f"{where}.{e}") from None
    except (TypeError, ValueError) as e:
        raise InputError(f"{where}: {e}") from None


def _coerce(v: Any, default: Any, where: str) -> Any:
    """Convert ``v`` to the type of the field's default (numbers may come as text)."""
    from ..settings import number
    if v is None:
        raise InputError(f"{where}: a value is required")
    if isinstance(default, bool):
        if isinstance(v, str) and v.lower() in ("true", "false", "yes", "no"):
            return v.lower() in ("true", "yes")
        if not isinstance(v, bool):
            raise InputError(f"{where}: expected true or false, got {v!r}")
        return v
    if isinstance(default, (int, float)) or default is None:
        return number(v, where, integer=isinstance(default, int), text=True)
    if isinstance(default, str):
        if not isinstance(v, str):
            raise InputError(f"{where}: expected text, got {v!r}")
        return v
    if isinstance(default, tuple):
        if not isinstance(v, (list, tuple)):
            raise InputError(f"{where}: expected a list, got {v!r}")
        return tuple(v)
    return v


def make_strategy(name: str, side: Side, params: dict[str, Any] | None = None) -> Strategy:
    """Instantiate the registered strategy ``name`` for ``side`` with ``params``."""
    _load_plugins()
    info = STRATEGIES.get(name)
    if info is None or info.side != side:
        raise unknown_name(f"{side} strategy", name, strategy_names(side))
    return info.factory(coerce_params(info.params_type, params or {}, name))


_plugins_loaded = False


def _load_plugins() -> None:
    """Register the strategies of installed packages that declare an
    ``encircle.strategies`` entry point (each names a Strategy subclass); the built-ins
    are listed from the catalogue and imported when first made."""
    global _plugins_loaded
    if _plugins_loaded:
        return
    _plugins_loaded = True
    from importlib.metadata import entry_points

    for ep in entry_points(group="encircle.strategies"):
        cls = ep.load()
        if isinstance(cls, type) and issubclass(cls, Strategy) and cls.name not in STRATEGIES:
            register(cls)
