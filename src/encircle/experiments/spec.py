"""Experiment files: a named grid of trials (scenarios × strategies × parameters × seeds).

An experiment file is YAML (or JSON / TOML, by extension)::

    name: fig5
    description: capture rate vs obstacle count (Fig. 5)
    scenarios:
      fig5: {obstacles: {from: 0, to: 32, step: 4}}   # name -> parameter grid
    pursuers: [oa-ecbvc, oavc]                         # names, or name -> parameter grid
    evaders: voronoi-centroid                          # default voronoi-centroid
    seeds: {from: 0, to: 39}                           # inclusive; or a count, or a list
    dynamics: single                                   # optional; a name or a list
    max_time: 120                                      # optional [s]; a number or a list

A parameter grid maps each parameter to one value, a list of values (one grid axis) or
an inclusive range ``{from, to, step}``; to pass a list as one value, wrap it in a list.
``groups`` is an optional list of sub-grids, each a mapping of the keys above that
overrides the top-level ones; the experiment's trials are the union of its groups'.

:func:`load_experiment` validates the file (unknown keys, bad ranges, unknown names) and
raises :class:`~encircle.errors.InputError` naming the key; :meth:`Experiment.trials`
expands it into :class:`~encircle.experiments.trials.TrialSpec` values.
"""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
import math
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any

from ..core import DEFAULT_EVADER, DEFAULT_PURSUERS
from ..errors import InputError, suggest
from ..settings import check_keys, number
from .trials import TrialSpec

__all__ = ["Experiment", "Group", "check_names", "experiment_from_dict", "load_experiment", "trust_models"]

GRID_KEYS = ("scenarios", "pursuers", "evaders", "seeds", "dynamics", "max_time")
#: The most trials one experiment file may ask for (every group's grid product), checked
#: before any trial is listed.
MAX_TRIALS = 1_000_000
#: The most worker processes (or batched-engine threads) a sweep or a comparison starts
#: (``--jobs``).
MAX_JOBS = 1024
TOP_KEYS = ("name", "description", *GRID_KEYS, "groups")
DEFAULTS: dict[str, Any] = {"pursuers": DEFAULT_PURSUERS, "evaders": DEFAULT_EVADER}

#: A parameter grid, frozen: ((param, (value, ...)), ...).
Grid = tuple[tuple[str, tuple[Any, ...]], ...]


@dataclass(frozen=True)
class Group:
    """One cartesian block of trials. Each of ``scenarios``, ``pursuers``, ``evaders`` is
    ((name, grid), ...); ``seeds`` (int, ...); ``dynamics`` and ``max_time`` tuples whose
    ``None`` means the scenario's own."""

    scenarios: tuple[tuple[str, Grid], ...]
    pursuers: tuple[tuple[str, Grid], ...]
    evaders: tuple[tuple[str, Grid], ...]
    seeds: tuple[int, ...]
    dynamics: tuple[str | None, ...]
    max_time: tuple[float | None, ...]
    where: str  # the key path of this group in the file, for error messages

    @property
    def size(self) -> int:
        """How many trials :meth:`trials` lists, computed without listing them."""

        def points(named: tuple[tuple[str, Grid], ...]) -> int:
            return sum(math.prod(len(values) for _, values in grid) for _, grid in named)

        axes = (points(self.scenarios), points(self.pursuers), points(self.evaders))
        return math.prod(axes) * len(self.seeds) * len(self.dynamics) * len(self.max_time)

    def trials(self) -> list[TrialSpec]:
        out = []
        for (sc, sc_grid), (p, p_grid), (e, e_grid), dyn, t_max in itertools.product(
            self.scenarios, self.pursuers, self.evaders, self.dynamics, self.max_time
        ):
            for sc_params, p_params, e_params in itertools.product(_points(sc_grid), _points(p_grid), _points(e_grid)):
                for seed in self.seeds:
                    out.append(
                        TrialSpec.make(
                            sc,
                            seed,
                            p,
                            e,
                            scenario_params=sc_params,
                            pursuer_params=p_params,
                            evader_params=e_params,
                            dynamics=dyn,
                            max_time=t_max,
                        )
                    )
        return out


@dataclass(frozen=True)
class Experiment:
    """A validated experiment: ``name``, ``description`` and its groups of trials."""

    name: str
    description: str
    groups: tuple[Group, ...]
    source: str = "<experiment>"

    def trials(self) -> list[TrialSpec]:
        """Every trial once, in file order (groups, then scenarios, strategies, grids, seeds)."""
        seen: dict[str, TrialSpec] = {}
        for g in self.groups:
            for t in g.trials():
                seen.setdefault(t.key, t)
        return list(seen.values())

    @cached_property
    def hash(self) -> str:
        """A digest of the name and the trials (not of the file's layout or comments)."""
        h = hashlib.sha256(self.name.encode())
        for t in self.trials():
            h.update(t.key.encode())
        return h.hexdigest()[:16]


def _points(grid: Grid) -> list[dict[str, Any]]:
    names = [k for k, _ in grid]
    return [dict(zip(names, combo)) for combo in itertools.product(*(v for _, v in grid))]


def _range(spec: dict, where: str) -> tuple[Any, ...]:
    """``{from, to, step}``, inclusive; integers stay integers."""
    check_keys(spec, where, ("from", "to", "step"), required=("from", "to"))
    raw = (spec["from"], spec["to"], spec.get("step", 1))
    lo = number(raw[0], f"{where}.from")
    hi = number(raw[1], f"{where}.to")
    if hi < lo:
        raise InputError(f"{where}.to: must be >= from ({raw[0]!r}), got {raw[1]!r}")
    step = number(raw[2], f"{where}.step", positive=True)
    count = math.floor((hi - lo) / step + 1e-9) + 1
    if count > 1_000_000:
        raise InputError(f"{where}: {count} values is too many")
    if all(isinstance(x, int) for x in raw):
        return tuple(raw[0] + i * raw[2] for i in range(count))
    return tuple(round(lo + i * step, 12) for i in range(count))


def _freeze(v: Any) -> Any:
    if isinstance(v, list):
        return tuple(_freeze(x) for x in v)
    if isinstance(v, dict):
        return tuple(sorted((str(k), _freeze(x)) for k, x in v.items()))
    return v


def _values(v: Any, where: str) -> tuple[Any, ...]:
    """One grid axis: a scalar, a list of values or a range mapping."""
    if isinstance(v, dict):
        return _range(v, where)
    if isinstance(v, list):
        if not v:
            raise InputError(f"{where}: empty list of values")
        values = tuple(_freeze(x) for x in v)
        if len(set(map(repr, values))) != len(values):
            raise InputError(f"{where}: repeated values in {v!r}")
        return values
    if isinstance(v, float) and not math.isfinite(v):
        raise InputError(f"{where}: must be finite, got {v!r}")
    return (v,)


def _grid(v: Any, where: str) -> Grid:
    if v is None:
        return ()
    if not isinstance(v, dict):
        raise InputError(f"{where}: expected a mapping of parameters to values, got {v!r}")
    return tuple((str(k), _values(x, f"{where}.{k}")) for k, x in v.items())


def _named(v: Any, where: str) -> tuple[tuple[str, Grid], ...]:
    """``name``, ``[name, ...]`` or ``{name: grid, ...}``."""
    if isinstance(v, str):
        v = [v]
    if isinstance(v, list):
        if not v:
            raise InputError(f"{where}: empty list")
        out = []
        for i, x in enumerate(v):
            if isinstance(x, dict) and len(x) == 1:
                (name, grid), = x.items()
                out.append((str(name), _grid(grid, f"{where}.{name}")))
            elif isinstance(x, str) and x:
                out.append((x, ()))
            else:
                raise InputError(f"{where}[{i}]: expected a name, got {x!r}")
    elif isinstance(v, dict):
        if not v:
            raise InputError(f"{where}: empty mapping")
        out = [(str(k), _grid(g, f"{where}.{k}")) for k, g in v.items()]
    else:
        raise InputError(f"{where}: expected a name, a list of names or a mapping, got {v!r}")
    names = [n for n, _ in out]
    if len(set(names)) != len(names):
        raise InputError(f"{where}: a name appears twice")
    return tuple(out)


def _seeds(v: Any, where: str) -> tuple[int, ...]:
    if isinstance(v, bool):
        raise InputError(f"{where}: expected a count, a list or a range of seeds, got {v!r}")
    if isinstance(v, int):
        if v < 1:
            raise InputError(f"{where}: a count of seeds must be >= 1, got {v}")
        if v > MAX_TRIALS:
            raise InputError(f"{where}: a count of seeds must be at most {MAX_TRIALS:,}, got {v}")
        return tuple(range(v))
    if isinstance(v, dict):
        seeds = _range(v, where)
    elif isinstance(v, list):
        seeds = _values(v, where)
    else:
        raise InputError(f"{where}: expected a count, a list or a range of seeds, got {v!r}")
    for s in seeds:
        if isinstance(s, float) or not isinstance(s, int) or isinstance(s, bool):
            raise InputError(f"{where}: seeds must be non-negative integers, got {s!r}")
        number(s, where, integer=True, non_negative=True)
    return tuple(seeds)


def _dynamics(v: Any, where: str) -> tuple[str | None, ...]:
    values = _values(v, where) if v is not None else (None,)
    for x in values:
        if x is not None and not (isinstance(x, str) and x):
            raise InputError(f"{where}: expected a dynamics name, got {x!r}")
    return values


def _max_time(v: Any, where: str) -> tuple[float | None, ...]:
    values = _values(v, where) if v is not None else (None,)
    return tuple(None if x is None else number(x, where, positive=True) for x in values)


def _group(d: dict, where: str, base: Path | None) -> Group:
    prefix = f"{where}." if where else ""
    for k in ("scenarios", "seeds"):
        if d.get(k) is None:
            raise InputError(f"{prefix}{k}: missing required key")
    scenarios = _named(d["scenarios"], f"{prefix}scenarios")
    if base is not None:  # scenario files are relative to the experiment file
        scenarios = tuple((_resolve(name, base), grid) for name, grid in scenarios)
    return Group(
        scenarios=scenarios,
        pursuers=_named(d.get("pursuers"), f"{prefix}pursuers"),
        evaders=_named(d.get("evaders"), f"{prefix}evaders"),
        seeds=_seeds(d["seeds"], f"{prefix}seeds"),
        dynamics=_dynamics(d.get("dynamics"), f"{prefix}dynamics"),
        max_time=_max_time(d.get("max_time"), f"{prefix}max_time"),
        where=where,
    )


def _resolve(name: str, base: Path) -> str:
    """A scenario file's path relative to the experiment file's directory ``base``; a
    built-in's name, or a shipped scenario's when no file is there, stays a name."""
    from ..recipes import find_recipe
    from ..world import BUILTIN_SCENARIOS

    if name in BUILTIN_SCENARIOS or not (Path(name).suffix or "/" in name):
        return name
    path = Path(name)
    path = path if path.is_absolute() else (base / path).resolve()
    return name if not path.exists() and find_recipe(name, "scenario") is not None else str(path)


def experiment_from_dict(data: Any, source: str = "<experiment>", base: Path | None = None) -> Experiment:
    """Validate the structure of an experiment mapping (not the names it uses)."""
    try:
        check_keys(data, "", TOP_KEYS)
        name = data.get("name")
        if not isinstance(name, str) or not name.strip():
            raise InputError("name: missing or not a non-empty string")
        description = data.get("description") or ""
        if not isinstance(description, str):
            raise InputError("description: expected a string")
        top = DEFAULTS | {k: data[k] for k in GRID_KEYS if k in data}
        parts = data.get("groups")
        if parts is None:
            groups = (_group(top, "", base),)
        else:
            if not isinstance(parts, list) or not parts:
                raise InputError("groups: expected a non-empty list of mappings")
            groups = []
            for i, part in enumerate(parts):
                check_keys(part, f"groups[{i}]", GRID_KEYS)
                groups.append(_group(top | part, f"groups[{i}]", base))
            groups = tuple(groups)
        total = sum(g.size for g in groups)
        if total > MAX_TRIALS:
            sizes = ", ".join(f"{g.where or 'the grid'}: {g.size:,}" for g in groups)
            raise InputError(f"asks for {total:,} trials ({sizes}); at most {MAX_TRIALS:,} per experiment file")
    except InputError as e:
        raise InputError(f"{source}: {e}") from None
    return Experiment(name.strip(), description, groups, source)


def check_names(experiment: Experiment) -> None:
    """Check that every scenario, strategy, parameter and dynamics name exists and that
    every value is accepted, building each distinct scenario once; InputError naming the key."""
    from ..strategies.base import STRATEGIES, _load_plugins, coerce_params, strategy_names
    from ..world import BUILTIN_SCENARIOS, load_scenario
    from ..world.scenario import check_dynamics

    _load_plugins()
    built: set = set()
    for g in experiment.groups:
        prefix = f"{experiment.source}: {g.where + '.' if g.where else ''}"
        for key, side, named in (("pursuers", "pursuer", g.pursuers), ("evaders", "evader", g.evaders)):
            for name, grid in named:
                info = STRATEGIES.get(name)
                if info is None or info.side != side:
                    choices = strategy_names(side)
                    raise InputError(f"{prefix}{key}: unknown {side} strategy {name!r}{suggest(name, choices)}")
                for point in _points(grid):
                    coerce_params(info.params_type, point, f"{prefix}{key}.{name}")
        for dyn in g.dynamics:
            if dyn is not None:
                check_dynamics(dyn, f"{prefix}dynamics")
        for name, grid in g.scenarios:
            for point in _points(grid):
                ident = (name, tuple(sorted(point.items())), g.seeds[0])
                if ident in built:
                    continue
                built.add(ident)
                if name in BUILTIN_SCENARIOS:
                    BUILTIN_SCENARIOS[name].parameters(point, f"{prefix}scenarios.{name}")
                try:
                    load_scenario(name, seed=g.seeds[0], **point)
                except InputError as e:
                    raise InputError(f"{prefix}scenarios.{name}: {e}") from None


def trust_models(experiment: Experiment, option: str = "--trust-model") -> Experiment:
    """``experiment`` with ``trust: true`` in every ``policy`` evader's parameters (its
    model files may need unpickling: docs/rl.md); an InputError naming ``option`` if
    it has no policy evader."""
    groups, found = [], False
    for g in experiment.groups:
        evaders = []
        for name, grid in g.evaders:
            if name == "policy":
                found = True
                grid = (*((k, v) for k, v in grid if k != "trust"), ("trust", (True,)))
            evaders.append((name, grid))
        groups.append(dataclasses.replace(g, evaders=tuple(evaders)))
    if not found:
        raise InputError(f"{option}: trusts a policy evader's model file, but {experiment.source} has no policy evader")
    return dataclasses.replace(experiment, groups=tuple(groups))


def load_experiment(path: str | Path, check: bool = True) -> Experiment:
    """Read and validate an experiment file, or the experiment the package ships under
    that name (``paper/fig5``, see :mod:`encircle.recipes`; a file at that path wins);
    ``check`` also resolves every name (:func:`check_names`)."""
    from ..recipes import resolve
    from ..world.loader import read_mapping

    path = resolve(path, "experiment")
    exp = experiment_from_dict(read_mapping(path, "experiment file"), source=path.name, base=path.parent)
    if check:
        check_names(exp)
    return exp
