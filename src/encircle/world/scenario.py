"""Scenarios: the arena, the obstacles and both teams, validated once.

A :class:`Scenario` is immutable; build variants with :func:`dataclasses.replace` and
check them with :func:`validate`. :func:`scenario_from_dict` turns a YAML/JSON mapping
into a Scenario and rejects every bad item with an :class:`~encircle.errors.InputError`
naming it (``pursuers.positions[2]``, ``obstacles[4]``, ``world.xmax``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import InputError, suggest
from ..geometry.polygon import as_convex_polygon, signed_distance
from ..settings import check_keys, number
from .planner import MPCSettings, mpc_from_dict
from .uncertainty import Uncertainty, uncertainty_from_dict

__all__ = [
    "DYNAMICS",
    "MAX_STEPS",
    "Box",
    "Scenario",
    "Team",
    "check_dynamics",
    "scenario_from_dict",
    "steps_for",
    "validate",
]

#: Robot models a scenario can name (``dynamics`` key); ``single`` is the clamped
#: single integrator of ALGORITHM.md §3.
DYNAMICS = ("single", "triple", "unicycle")


def check_dynamics(name: Any, where: str = "dynamics") -> str:
    """``name`` if it is a robot model of :data:`DYNAMICS`, else an InputError naming ``where``."""
    if name not in DYNAMICS:
        raise InputError(f"{where}: unknown model {name!r}{suggest(str(name), DYNAMICS)}")
    return name


#: The most steps one trial may take (max_time / dt): a bound on the work and on the
#: recorded trajectory's memory, checked before either.
MAX_STEPS = 1_000_000


def steps_for(max_time: float, dt: float) -> int:
    """The steps a trial of ``max_time`` [s] takes at ``dt`` [s]: ⌈max_time/Δt⌉, a
    nanostep of round-off forgiven (0.3 s at Δt = 0.1 s is 3 steps). More than
    :data:`MAX_STEPS` (or an infinite ratio) is an InputError naming both."""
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
    escape; ``obstacles`` are convex CCW (k, 2) arrays.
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
            "evader": team(self.evader, True),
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
        return d


_TOP = {
    "name", "description", "dt", "max_time", "capture_radius", "world", "escape", "pursuers", "evader", "obstacles",
    "dynamics", "uncertainty", "mpc",
}
_REQUIRED = ("dt", "max_time", "capture_radius", "world", "pursuers", "evader")
_BOX = ("xmin", "ymin", "xmax", "ymax")
_LIMITS = ("max_acceleration", "max_jerk", "max_turn_rate")
_PURSUERS = {"radius", "max_speed", "positions", "strategy", "params", *_LIMITS}
_EVADER = {"radius", "max_speed", "position", "strategy", "params", *_LIMITS}


def _point(v: Any, where: str) -> np.ndarray:
    if not isinstance(v, (list, tuple)) or len(v) != 2:
        raise InputError(f"{where}: expected [x, y], got {v!r}")
    return np.array([number(v[0], f"{where}[0]"), number(v[1], f"{where}[1]")])


def _box(d: Any, where: str) -> Box:
    d = check_keys(d, where, set(_BOX), _BOX)
    b = Box(*(number(d[k], f"{where}.{k}") for k in _BOX))
    if not b.xmin < b.xmax:
        raise InputError(f"{where}: xmin ({b.xmin}) must be below xmax ({b.xmax})")
    if not b.ymin < b.ymax:
        raise InputError(f"{where}: ymin ({b.ymin}) must be below ymax ({b.ymax})")
    return b


def _radii(v: Any, n: int, where: str) -> np.ndarray:
    if isinstance(v, (list, tuple)):
        if len(v) != n:
            raise InputError(f"{where}: {len(v)} radii for {n} robots")
        return np.array([number(x, f"{where}[{i}]", positive=True) for i, x in enumerate(v)])
    return np.full(n, number(v, where, positive=True))


def _strategy_fields(d: dict[str, Any], where: str) -> tuple[str | None, dict[str, Any]]:
    s = d.get("strategy")
    if s is not None and not isinstance(s, str):
        raise InputError(f"{where}.strategy: expected a name, got {s!r}")
    p = d.get("params", {}) or {}
    if not isinstance(p, dict):
        raise InputError(f"{where}.params: expected a mapping, got {p!r}")
    return s, dict(p)


def _limits(d: dict[str, Any], where: str) -> dict[str, Any]:
    """The team's optional limits that are set (``Team`` keyword arguments), each positive."""
    return {k: number(d[k], f"{where}.{k}", positive=True) for k in _LIMITS if d.get(k) is not None}


def scenario_from_dict(d: Any, default_name: str = "scenario") -> Scenario:
    """Parse and validate a scenario mapping (the YAML schema in the README)."""
    d = check_keys(d, "", _TOP, _REQUIRED)
    name = d.get("name", default_name)
    if not isinstance(name, str) or not name:
        raise InputError(f"name: expected a non-empty string, got {name!r}")
    dyn = check_dynamics(d.get("dynamics", "single"))
    pd = check_keys(d["pursuers"], "pursuers", _PURSUERS, ("radius", "max_speed", "positions"))
    pos = pd["positions"]
    if not isinstance(pos, (list, tuple)) or len(pos) == 0:
        raise InputError("pursuers.positions: needs at least one pursuer")
    ppos = np.array([_point(p, f"pursuers.positions[{i}]") for i, p in enumerate(pos)])
    pursuers = Team(
        ppos,
        _radii(pd["radius"], len(ppos), "pursuers.radius"),
        number(pd["max_speed"], "pursuers.max_speed", positive=True),
        *_strategy_fields(pd, "pursuers"),
        **_limits(pd, "pursuers"),
    )
    ed = check_keys(d["evader"], "evader", _EVADER, ("radius", "max_speed", "position"))
    evader = Team(
        _point(ed["position"], "evader.position")[None, :],
        _radii(ed["radius"], 1, "evader.radius"),
        number(ed["max_speed"], "evader.max_speed", positive=True),
        *_strategy_fields(ed, "evader"),
        **_limits(ed, "evader"),
    )
    obs_raw = d.get("obstacles", []) or []
    if not isinstance(obs_raw, (list, tuple)):
        raise InputError(f"obstacles: expected a list of polygons, got {type(obs_raw).__name__}")
    obstacles = []
    for o, poly in enumerate(obs_raw):
        where = f"obstacles[{o}]"
        if not isinstance(poly, (list, tuple)):
            raise InputError(f"{where}: expected a list of [x, y] vertices")
        pts = [_point(v, f"{where}[{j}]") for j, v in enumerate(poly)]
        try:
            obstacles.append(as_convex_polygon(np.array(pts).reshape(-1, 2), where))
        except ValueError as e:
            raise InputError(str(e)) from None
    sc = Scenario(
        name=name,
        dt=number(d["dt"], "dt", positive=True),
        max_time=number(d["max_time"], "max_time", positive=True),
        capture_radius=number(d["capture_radius"], "capture_radius", positive=True),
        world=_box(d["world"], "world"),
        pursuers=pursuers,
        evader=evader,
        obstacles=tuple(obstacles),
        escape=_box(d["escape"], "escape") if d.get("escape") is not None else None,
        dynamics=dyn,
        description=str(d.get("description", "")),
        uncertainty=uncertainty_from_dict(d["uncertainty"]) if d.get("uncertainty") is not None else None,
        mpc=mpc_from_dict(d["mpc"]) if d.get("mpc") is not None else None,
    )
    if sc.mpc is not None and dyn != "triple":
        raise InputError(
            f"mpc: sets the triple integrator's planner, but the dynamics are {dyn!r} (add dynamics: triple)"
        )
    if steps_for(sc.max_time, sc.dt) == 0:  # bounded work, checked before any
        raise InputError(f"max_time / dt: {sc.max_time:g} s at dt = {sc.dt:g} s is not one step (lower dt)")
    validate(sc)
    return sc


def validate(sc: Scenario) -> Scenario:
    """Check the start state; raise InputError naming the first offending item.

    Start-state rules: every robot clear of every obstacle by its radius, pursuers not
    overlapping (d_ij ≥ r_i + r_j), the evader inside the world box (and the escape
    window), and not already within capture range (d_c > r_c).
    """
    P, R = sc.pursuers.positions, sc.pursuers.radii
    e, r_e = sc.evader.positions[0], float(sc.evader.radii[0])
    if not sc.world.contains(e):
        raise InputError(f"evader.position: {e.tolist()} is outside the world box {sc.world.to_dict()}")
    if sc.escape is not None and not sc.escape.contains(e):
        raise InputError(f"evader.position: {e.tolist()} starts outside the escape window")
    for o, poly in enumerate(sc.obstacles):
        for i, p in enumerate(P):
            d = signed_distance(poly, p)
            if d < R[i]:
                what = "inside" if d < 0 else f"{d:.3g} m from (radius {R[i]:g})"
                raise InputError(f"pursuers.positions[{i}]: {what} obstacles[{o}]")
        d = signed_distance(poly, e)
        if d < r_e:
            what = "inside" if d < 0 else f"{d:.3g} m from (radius {r_e:g})"
            raise InputError(f"evader.position: {what} obstacles[{o}]")
    n = len(P)
    for i in range(n):
        for j in range(i + 1, n):
            d = float(np.hypot(*(P[i] - P[j])))
            if d < R[i] + R[j]:
                raise InputError(
                    f"pursuers.positions[{i}] and [{j}]: overlap ({d:.3g} m apart, radii sum {R[i] + R[j]:g})"
                )
    dc = np.hypot(*(P - e).T)
    i = int(np.argmin(dc))
    if dc[i] <= sc.capture_radius:
        raise InputError(
            f"pursuers.positions[{i}]: already within capture range of the evader "
            f"({dc[i]:.3g} m ≤ capture_radius {sc.capture_radius:g})"
        )
    return sc
