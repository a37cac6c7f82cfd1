"""A scenario from a YAML/JSON mapping (:func:`scenario_from_dict`), every bad item
rejected with an :class:`~encircle.errors.InputError` naming it (``pursuers.positions[2]``,
``obstacles[4]``, ``world.xmax``), and the bounds on what a mapping may hold
(:data:`MAX_COORDINATE`, :data:`MAX_OBSTACLE_VERTICES`) checked before any geometry.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import InputError
from ..geometry.polygon import as_convex_polygon
from ..settings import check_keys, number
from .planner import mpc_from_dict
from .scenario import _LIMITS, Box, Scenario, Team, _end_rule, check_dynamics, validate
from .sensing_range import sensing_from_dict
from .uncertainty import uncertainty_from_dict

__all__ = ["MAX_COORDINATE", "MAX_OBSTACLE_VERTICES", "scenario_from_dict"]


_TOP = {
    "name", "description", "dt", "max_time", "capture_radius", "world", "escape", "pursuers", "evader", "evaders",
    "obstacles", "dynamics", "uncertainty", "mpc", "end", "sensing",
}
_REQUIRED = ("dt", "max_time", "capture_radius", "world", "pursuers")
_BOX = ("xmin", "ymin", "xmax", "ymax")
_PURSUERS = {"radius", "max_speed", "positions", "strategy", "params", *_LIMITS}
_EVADER = {"radius", "max_speed", "position", "strategy", "params", *_LIMITS}


#: The largest coordinate of a scene [m] (a million kilometres): squares of coordinates,
#: areas and distances then stay far inside floating point.
MAX_COORDINATE = 1e9
#: The most vertices one obstacle may have, checked before its geometry is.
MAX_OBSTACLE_VERTICES = 1_000


def _coordinate(v: Any, where: str) -> float:
    return number(v, where, within=MAX_COORDINATE)


def _point(v: Any, where: str) -> np.ndarray:
    if not isinstance(v, (list, tuple)) or len(v) != 2:
        raise InputError(f"{where}: expected [x, y], got {v!r}")
    return np.array([_coordinate(v[0], f"{where}[0]"), _coordinate(v[1], f"{where}[1]")])


def _box(d: Any, where: str) -> Box:
    d = check_keys(d, where, set(_BOX), _BOX)
    b = Box(*(_coordinate(d[k], f"{where}.{k}") for k in _BOX))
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


def _evader_team(d: dict[str, Any]) -> Team:
    """The evader side: ``evader:`` (one robot) or ``evaders:`` — a team mapping like
    ``pursuers:`` (``positions``, one ``radius`` or a list, ``max_speed``, ...), or a list of
    ``evader:`` entries that share everything but ``position`` and ``radius``."""
    if ("evader" in d) == ("evaders" in d):
        raise InputError("evader: give exactly one of evader (one robot) or evaders (a list or a team)")
    if "evader" in d:
        ed = check_keys(d["evader"], "evader", _EVADER, ("radius", "max_speed", "position"))
        return Team(
            _point(ed["position"], "evader.position")[None, :],
            _radii(ed["radius"], 1, "evader.radius"),
            number(ed["max_speed"], "evader.max_speed", positive=True),
            *_strategy_fields(ed, "evader"),
            **_limits(ed, "evader"),
        )
    raw = d["evaders"]
    if isinstance(raw, (list, tuple)):
        if len(raw) == 0:
            raise InputError("evaders: needs at least one evader")
        needed = ("radius", "max_speed", "position")
        entries = [check_keys(e, f"evaders[{k}]", _EVADER, needed) for k, e in enumerate(raw)]
        for k, e in enumerate(entries[1:], 1):
            for key in sorted(_EVADER - {"position", "radius"}):
                if e.get(key) != entries[0].get(key):
                    raise InputError(f"evaders[{k}].{key}: differs from evaders[0] (the evaders share one {key})")
        ed = dict(entries[0])
        ed["positions"] = [e["position"] for e in entries]
        ed["radius"] = [e["radius"] for e in entries]
        where = [f"evaders[{k}].position" for k in range(len(entries))]
        radius_where = "evaders.radius"
    else:
        ed = check_keys(raw, "evaders", _PURSUERS, ("radius", "max_speed", "positions"))
        if not isinstance(ed["positions"], (list, tuple)) or len(ed["positions"]) == 0:
            raise InputError("evaders.positions: needs at least one evader")
        where = [f"evaders.positions[{k}]" for k in range(len(ed["positions"]))]
        radius_where = "evaders.radius"
    pos = np.array([_point(p, w) for p, w in zip(ed["positions"], where)])
    return Team(
        pos,
        _radii(ed["radius"], len(pos), radius_where),
        number(ed["max_speed"], "evaders.max_speed", positive=True),
        *_strategy_fields(ed, "evaders"),
        **_limits(ed, "evaders"),
    )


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
    evader = _evader_team(d)
    obs_raw = d.get("obstacles", []) or []
    if not isinstance(obs_raw, (list, tuple)):
        raise InputError(f"obstacles: expected a list of polygons, got {type(obs_raw).__name__}")
    obstacles = []
    for o, poly in enumerate(obs_raw):
        where = f"obstacles[{o}]"
        if not isinstance(poly, (list, tuple)):
            raise InputError(f"{where}: expected a list of [x, y] vertices")
        if len(poly) > MAX_OBSTACLE_VERTICES:
            raise InputError(f"{where}: {len(poly):,} vertices, more than {MAX_OBSTACLE_VERTICES:,}")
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
        end=_end_rule(d.get("end", "all-captured")),
        sensing=sensing_from_dict(d["sensing"]) if d.get("sensing") is not None else None,
    )
    if sc.mpc is not None and dyn != "triple":
        raise InputError(
            f"mpc: sets the triple integrator's planner, but the dynamics are {dyn!r} (add dynamics: triple)"
        )
    validate(sc)  # bounded work (steps_for) checked before any
    return sc
