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
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from ..core import Observation, Plan, Side
from ..errors import InputError, unknown_name
from ..settings import check_keys, number
from ..world.scene import Scene

__all__ = [
    "STRATEGIES",
    "ChaseParams",
    "Strategy",
    "StrategyInfo",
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
    #: Plays a game of several evaders. Every built-in does but ``policy``, whose network
    #: was trained on the observation of one evader.
    several_evaders: ClassVar[bool] = True
    #: Plans from what one robot senses (a ``sensing`` key). Every built-in does but
    #: ``policy``, whose network was trained on every robot's position.
    limited_sensing: ClassVar[bool] = True

    @dataclass(frozen=True)
    class Params:
        pass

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
        self._radii = np.ascontiguousarray(radii, dtype=np.float64)
        self._obstacles = obstacles

    def regroup(self) -> None:
        """The pursuers chasing this mind's evader changed (several evaders): forget what
        was measured over the old group. Nothing by default."""


@dataclass(frozen=True)
class ChaseParams:
    """How a pursuer strategy chases in a game of several evaders
    (:mod:`~encircle.strategies.assignment`): assignment: the rule that gives each pursuer
    its evader, ``balanced`` (balanced nearest assignment with hysteresis) or ``nearest``;
    min_group: pursuers per chased evader while enough remain [-] (balanced);
    reassign_hysteresis: the fraction by which a new assignment must shorten the total
    pursuer–evader distance to replace the current one (1: reassign only when an evader
    leaves the game) (balanced)."""

    assignment: str = "balanced"
    min_group: int = 3
    reassign_hysteresis: float = 0.2

    def __post_init__(self):
        from .assignment import ASSIGNMENTS

        if self.assignment not in ASSIGNMENTS:
            raise InputError(f"assignment: expected one of {', '.join(ASSIGNMENTS)}, got {self.assignment!r}")
        if not self.min_group >= 1:
            raise InputError(f"min_group: must be at least 1, got {self.min_group}")
        if not 0 <= self.reassign_hysteresis <= 1:
            raise InputError(f"reassign_hysteresis: must be in [0, 1], got {self.reassign_hysteresis}")

    def assigner(self):
        """A new assigner of this rule (:func:`~encircle.strategies.assignment.make_assigner`)."""
        from .assignment import make_assigner

        return make_assigner(self.assignment, self.min_group, self.reassign_hysteresis)


@dataclass(frozen=True)
class StrategyInfo:
    name: str
    side: Side
    summary: str
    factory: Callable[..., Strategy]
    params_type: type


STRATEGIES: dict[str, StrategyInfo] = {}


def register(cls: type[Strategy]) -> type[Strategy]:
    """Register a Strategy subclass under ``cls.name`` (usable as a class decorator).

    Names are unique across both sides; registering a name twice is an error.
    """
    if cls.name in STRATEGIES and STRATEGIES[cls.name].factory is not cls:
        raise ValueError(f"strategy {cls.name!r} is already registered")
    STRATEGIES[cls.name] = StrategyInfo(cls.name, cls.side, cls.summary, cls, cls.Params)
    return cls


def strategy_names(side: Side | None = None) -> list[str]:
    _load_plugins()
    return sorted(k for k, v in STRATEGIES.items() if side is None or v.side == side)


def coerce_params(params_type: type, values: dict[str, Any], where: str) -> Any:
    """Build ``params_type`` from a mapping, each value converted to its field's type
    (numbers may come as text); errors name ``where.KEY`` and suggest near keys."""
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
    are registered by importing :mod:`encircle.strategies`, which every import of this
    module does first."""
    global _plugins_loaded
    if _plugins_loaded:
        return
    _plugins_loaded = True
    from importlib.metadata import entry_points

    for ep in entry_points(group="encircle.strategies"):
        cls = ep.load()
        if isinstance(cls, type) and issubclass(cls, Strategy) and cls.name not in STRATEGIES:
            register(cls)
