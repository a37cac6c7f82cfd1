"""Scenarios: the arena, the obstacles and both teams, validated once.

A :class:`Scenario` is immutable; build variants with :func:`dataclasses.replace` and
check them with :func:`validate`. The evader side is one :class:`Team`: one robot
(``evader:``) or several (``evaders:``, see
:func:`~encircle.world.parsing.scenario_from_dict`); ``end`` says when a game of several
evaders ends (:data:`END_RULES`). :func:`~encircle.world.parsing.scenario_from_dict`
(:mod:`encircle.world.parsing`) turns a YAML/JSON mapping into a Scenario and rejects
every bad item with an :class:`~encircle.errors.InputError` naming it
(``pursuers.positions[2]``, ``obstacles[4]``, ``world.xmax``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import InputError, suggest
from ..geometry.polygon import signed_distance
from ..names import DYNAMICS
from .planner import MPCSettings
from .sensing_range import SensingRange, minimum_sensing_range
from .uncertainty import LENGTHS, Uncertainty, needed_error_bound

__all__ = [
    "DYNAMICS",
    "END_RULES",
    "MAX_COORDINATE",
    "MAX_OBSTACLE_VERTICES",
    "MAX_STEPS",
    "Box",
    "Scenario",
    "Team",
    "check_dynamics",
    "check_scale",
    "check_sensing",
    "error_bound_shortfall",
    "evader_name",
    "scenario_from_dict",
    "steps_for",
    "validate",
]

#: The parsing's names, kept importable from here: :mod:`encircle.world.parsing` imports
#: this module, so they are looked up on first use (PEP 562).
_PARSING = ("MAX_COORDINATE", "MAX_OBSTACLE_VERTICES", "scenario_from_dict")

if TYPE_CHECKING:  # the same names, for type checkers and editors
    from .parsing import MAX_COORDINATE, MAX_OBSTACLE_VERTICES, scenario_from_dict


def __getattr__(name: str) -> Any:
    if name in _PARSING:
        from . import parsing

        return getattr(parsing, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def check_dynamics(name: Any, where: str = "dynamics") -> str:
    """``name`` if it is a robot model of :data:`DYNAMICS`, else an InputError naming ``where``."""
    if name not in DYNAMICS:
        raise InputError(f"{where}: unknown model {name!r}{suggest(str(name), DYNAMICS)}")
    return name


#: When a game of several evaders ends (the ``end`` key). ``all-captured`` (the default):
#: the pursuers win when every evader is captured, and the trial ends at the first escape.
#: ``count``: an evader that escapes leaves the game like a captured one, and the trial
#: goes on until none is left (or timeout); the metrics count how many were caught.
END_RULES = ("all-captured", "count")


def _end_rule(v: Any) -> str:
    if v not in END_RULES:
        raise InputError(f"end: expected one of {', '.join(END_RULES)}, got {v!r}{suggest(str(v), END_RULES)}")
    return v


#: The most steps one trial may take (max_time / dt): a bound on the work and on the
#: recorded trajectory's memory, checked before either.
MAX_STEPS = 1_000_000


def steps_for(max_time: float, dt: float) -> int:
    """The steps a trial of ``max_time`` [s] takes at ``dt`` [s]: ⌈max_time/Δt⌉, a
    nanostep of round-off forgiven (0.3 s at Δt = 0.1 s is 3 steps). More than
    :data:`MAX_STEPS` (or an infinite ratio) is an InputError naming both; ``dt`` longer
    than ``max_time`` (a trial of no step) one naming ``dt``."""
    if dt > max_time:
        raise InputError(f"dt: {dt:g} s is longer than max_time {max_time:g} s (a trial of no step); lower dt")
    ratio = max_time / dt - 1e-9
    if not ratio <= MAX_STEPS:
        raise InputError(
            f"max_time / dt: {max_time:g} s at dt = {dt:g} s is more than {MAX_STEPS:,} steps "
            "(raise dt or lower max_time)"
        )
    return math.ceil(ratio)


@dataclass(frozen=True)
class Box:
    """Axis-aligned box ``[xmin, xmax] × [ymin, ymax]`` [m]."""

    xmin: float
    ymin: float
    xmax: float
    ymax: float

    def as_array(self) -> np.ndarray:
        """(4,) ``[xmin, ymin, xmax, ymax]``, the layout the kernels take."""
        return np.array([self.xmin, self.ymin, self.xmax, self.ymax], dtype=np.float64)

    def contains(self, p) -> bool:
        return bool(self.xmin <= p[0] <= self.xmax and self.ymin <= p[1] <= self.ymax)

    def to_dict(self) -> dict[str, float]:
        return {"xmin": self.xmin, "ymin": self.ymin, "xmax": self.xmax, "ymax": self.ymax}


_LIMITS = ("max_acceleration", "max_jerk", "max_turn_rate")


@dataclass(frozen=True, eq=False)
class Team:
    """One side's robots: positions (n, 2) [m], radii (n,) [m], top speed [m/s]."""

    positions: np.ndarray
    radii: np.ndarray
    max_speed: float
    strategy: str | None = None
    params: dict[str, Any] = field(default_factory=dict)
    #: Higher-order limits (None: the mover's defaults): a_max [m/s²], j_max [m/s³],
    #: ω_max [rad/s] (triple integrator, unicycle).
    max_acceleration: float | None = None
    max_jerk: float | None = None
    max_turn_rate: float | None = None

    @property
    def size(self) -> int:
        return int(self.positions.shape[0])


@dataclass(frozen=True, eq=False)
class Scenario:
    """Everything a trial needs but the strategies and the seed.

    ``world`` bounds the evader's cell (Eq. 20); leaving ``escape`` (when given) is an
    escape; ``obstacles`` are convex CCW (k, 2) arrays. ``evader`` holds one robot, or
    several (``evader.size`` > 1: every evader of the game, one strategy for all);
    ``end`` is the rule of :data:`END_RULES` for several evaders.
    """

    name: str
    dt: float
    max_time: float
    capture_radius: float
    world: Box
    pursuers: Team
    evader: Team
    obstacles: tuple[np.ndarray, ...] = ()
    escape: Box | None = None
    dynamics: str = "single"
    description: str = ""
    uncertainty: Uncertainty | None = None
    #: Receding-horizon planner settings of the triple integrator (None: the defaults).
    mpc: MPCSettings | None = None
    end: str = "all-captured"
    #: Limited sensing and communication (None: every robot knows every position).
    sensing: SensingRange | None = None

    @property
    def evader_count(self) -> int:
        """The number of evaders m (1 for the paper's game)."""
        return self.evader.size

    @property
    def max_steps(self) -> int:
        """The most steps a trial may take: :func:`steps_for` of ``max_time`` and ``dt``."""
        return steps_for(self.max_time, self.dt)

    def to_dict(self) -> dict[str, Any]:
        """A plain mapping that :func:`scenario_from_dict` reads back to an equal scenario."""

        def team(t: Team, single: bool) -> dict[str, Any]:
            r = t.radii.tolist()
            d: dict[str, Any] = {"radius": r[0] if len(set(r)) == 1 else r, "max_speed": t.max_speed}
            if single:
                d["position"] = t.positions[0].tolist()
            else:
                d["positions"] = t.positions.tolist()
            if t.strategy:
                d["strategy"] = t.strategy
            if t.params:
                d["params"] = dict(t.params)
            for k in _LIMITS:
                if getattr(t, k) is not None:
                    d[k] = getattr(t, k)
            return d

        d: dict[str, Any] = {
            "name": self.name,
            "dt": self.dt,
            "max_time": self.max_time,
            "capture_radius": self.capture_radius,
            "world": self.world.to_dict(),
            "pursuers": team(self.pursuers, False),
            **({"evader": team(self.evader, True)} if self.evader.size == 1 else {"evaders": team(self.evader, False)}),
            "obstacles": [o.tolist() for o in self.obstacles],
            "dynamics": self.dynamics,
        }
        if self.escape is not None:
            d["escape"] = self.escape.to_dict()
        if self.description:
            d["description"] = self.description
        if self.uncertainty is not None and self.uncertainty.active:
            d["uncertainty"] = self.uncertainty.to_dict()
        if self.mpc is not None and self.mpc.to_dict():
            d["mpc"] = self.mpc.to_dict()
        if self.end != "all-captured":
            d["end"] = self.end
        if self.sensing is not None:
            d["sensing"] = self.sensing.to_dict()
        return d


def check_scale(sc: Scenario) -> Scenario:
    """Refuse a step or an uncertainty too large for the scene; InputError naming the key.

    With L the world box's shorter side and r_max the largest robot radius:

    - ``dt``: each team's ``max_speed × dt`` must be less than L (no robot crosses the
      world in one step), and ``dt`` at most ``max_time`` (:func:`steps_for`);
    - every ``uncertainty`` length ℓ (``position_noise``, ``noise_bound``,
      ``actuation_noise``, ``actuation_bound``, ``error_bound``) must keep r_max + ℓ
      below L / 2: a robot inflated (or displaced) by ℓ still fits in the world.
    """
    side = min(sc.world.xmax - sc.world.xmin, sc.world.ymax - sc.world.ymin)
    for where, team in (("pursuers", sc.pursuers), ("evader", sc.evader)):
        if not team.max_speed * sc.dt < side:
            raise InputError(
                f"dt: {sc.dt:g} s lets the {where} ({where}.max_speed {team.max_speed:g} m/s) move "
                f"{team.max_speed * sc.dt:g} m in one step, not less than the world's shorter side {side:g} m; lower dt"
            )
    steps_for(sc.max_time, sc.dt)
    u = sc.uncertainty
    if u is not None:
        r_max = float(max(sc.pursuers.radii.max(), sc.evader.radii.max()))
        for key in LENGTHS:
            value = getattr(u, key)
            if value is not None and not r_max + value < side / 2:
                raise InputError(
                    f"uncertainty.{key}: {value:g} m is too large for the scene: the largest radius "
                    f"{r_max:g} m plus it must be less than half the world's shorter side ({side / 2:g} m)"
                )
    check_sensing(sc)
    return sc


def check_sensing(sc: Scenario) -> Scenario:
    """Refuse a ``sensing`` range below :func:`~encircle.world.sensing_range.minimum_sensing_range`
    (naming it and the minimum), which depends on the robot model (the triple
    integrator's committed plans reach over its horizon) and on a declared error bound
    (it inflates the radii)."""
    s = sc.sensing
    if s is None:
        return sc
    for key, side, value in (("range", "pursuer", s.range), ("evader_range", "evader", s.evaders)):
        if value is None:
            continue
        low, why = minimum_sensing_range(sc, side)
        if value < low:
            named = key if key == "range" or s.evader_range is not None else "range (the evaders' too)"
            raise InputError(
                f"sensing.{named}: {value:g} m is below the safe minimum {low:.4g} m ({why}): robots closer than "
                "that must sense each other to stay apart"
            )
    return sc


def error_bound_shortfall(sc: Scenario) -> str | None:
    """Why the declared ``uncertainty.error_bound`` is too small, with the bound needed
    (:func:`~encircle.world.uncertainty.needed_error_bound`), or None: no bound declared,
    or it covers the error."""
    u = sc.uncertainty
    if u is None or u.error_bound is None:
        return None
    speed = max(sc.pursuers.max_speed, sc.evader.max_speed)
    needed, why = needed_error_bound(u, sc.dynamics, sc.dt, speed)
    if u.error_bound >= needed * (1.0 - 1e-9):
        return None
    where = f"uncertainty.error_bound: {u.error_bound:g} m"
    if math.isinf(needed):
        return f"{where} cannot cover the position error: {why}; collisions are counted, not prevented"
    return (
        f"{where} is less than the position error noise and delay can add, {needed:.4g} m ({why}); "
        f"declare error_bound: {needed:.4g} or more, or robots may collide"
    )
def evader_name(sc: Scenario, k: int) -> str:
    """How errors name evader ``k``: ``evader.position`` alone, ``evaders[k]`` among several."""
    return "evader.position" if sc.evader.size == 1 else f"evaders[{k}]"


def validate(sc: Scenario) -> Scenario:
    """Check the start state and the scale; raise InputError naming the first offending item.

    Start-state rules: every robot clear of every obstacle by its radius, pursuers not
    overlapping (d_ij ≥ r_i + r_j), nor evaders, every evader inside the world box (and
    the escape window), and not already within capture range (d_c > r_c). Scale:
    :func:`check_scale`.
    """
    check_scale(sc)
    P, R = sc.pursuers.positions, sc.pursuers.radii
    E, RE = sc.evader.positions, sc.evader.radii
    if sc.end not in END_RULES:
        _end_rule(sc.end)
    for k, e in enumerate(E):
        if not sc.world.contains(e):
            raise InputError(f"{evader_name(sc, k)}: {e.tolist()} is outside the world box {sc.world.to_dict()}")
        if sc.escape is not None and not sc.escape.contains(e):
            raise InputError(f"{evader_name(sc, k)}: {e.tolist()} starts outside the escape window")
    for o, poly in enumerate(sc.obstacles):
        for i, p in enumerate(P):
            d = signed_distance(poly, p)
            if d < R[i]:
                what = "inside" if d < 0 else f"{d:.3g} m from (radius {R[i]:g})"
                raise InputError(f"pursuers.positions[{i}]: {what} obstacles[{o}]")
        for k, e in enumerate(E):
            d = signed_distance(poly, e)
            if d < RE[k]:
                what = "inside" if d < 0 else f"{d:.3g} m from (radius {RE[k]:g})"
                raise InputError(f"{evader_name(sc, k)}: {what} obstacles[{o}]")
    for X, RX, name in ((P, R, "pursuers.positions"), (E, RE, "evaders")):
        n = len(X)
        for i in range(n):
            for j in range(i + 1, n):
                d = float(np.hypot(*(X[i] - X[j])))
                if d < RX[i] + RX[j]:
                    raise InputError(
                        f"{name}[{i}] and [{j}]: overlap ({d:.3g} m apart, radii sum {RX[i] + RX[j]:g})"
                    )
    for k, e in enumerate(E):
        dc = np.hypot(*(P - e).T)
        i = int(np.argmin(dc))
        if dc[i] <= sc.capture_radius:
            whom = "the evader" if len(E) == 1 else f"evaders[{k}]"
            raise InputError(
                f"pursuers.positions[{i}]: already within capture range of {whom} "
                f"({dc[i]:.3g} m ≤ capture_radius {sc.capture_radius:g})"
            )
    return sc
