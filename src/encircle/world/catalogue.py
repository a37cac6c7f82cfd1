"""The built-in scenarios as data: name, summary, parameters and whether the layout is
drawn from the seed; importable without numpy, so ``encircle scenarios`` and shell
completion start at once.

Each entry is declared here once; its layout, ``build(seed, **params) -> Scenario``, is
the function :mod:`encircle.world.builtin` registers under the same name, imported on
the first build.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

from ..errors import unknown_name

if TYPE_CHECKING:
    from .scenario import Scenario

__all__ = ["BUILTIN_SCENARIOS", "MAX_COUNTS", "SHARED_PARAMS", "BuiltinScenario", "builtin_scenario"]


@dataclass(frozen=True)
class BuiltinScenario:
    """A registered scenario factory: its parameters are ``{name: (default, doc)}``."""

    name: str
    summary: str
    params: dict[str, tuple[Any, str]]
    seeded: bool

    @property
    def build(self) -> Callable[..., Scenario]:
        """The layout, ``build(seed, **params) -> Scenario`` (:mod:`encircle.world.builtin`)."""
        from .builtin import LAYOUTS

        return LAYOUTS[self.name]

    def __call__(self, seed: int = 0, **params: Any) -> Scenario:
        from ..settings import number
        from .scenario import validate
        from .sensing_range import sensing_from_dict

        merged = self.parameters(params)
        sensing = {
            k: merged.pop(f"{p}{k}") for p, k in (("sensing_", "range"), ("", "communication"), ("", "evader_range"))
        }
        dt = merged.pop("dt")
        sc = self.build(seed, **merged)
        if dt is not None:
            sc = replace(sc, dt=number(dt, f"{self.name}.dt", positive=True))
        if any(v is not None for v in sensing.values()):
            given = {k: v for k, v in sensing.items() if v is not None}
            sc = replace(sc, sensing=sensing_from_dict(given, f"{self.name}.sensing"))
        return validate(sc)

    def parameters(self, params: dict[str, Any], where: str | None = None) -> dict[str, Any]:
        """Every parameter: the defaults with ``params`` over them, checked (unknown names,
        counts that are not non-negative integers, more than :data:`MAX_COUNTS`, no
        pursuers); errors name ``where.KEY`` (``where``
        defaults to the scenario's name: ``fig5.obstacles``)."""
        from ..settings import check_keys, number  # here: the catalogue is read without yaml

        where = self.name if where is None else where
        check_keys(params, where, self.params, what="parameter")
        merged = {k: v[0] for k, v in self.params.items()} | params
        for k, v in merged.items():
            default = self.params[k][0]
            if isinstance(default, int) and not isinstance(default, bool):
                merged[k] = n = number(v, f"{where}.{k}", integer=True, non_negative=True)
                low, high = (1 if k in ("pursuers", "evaders") else 0), MAX_COUNTS.get(k, n)
                if not low <= n <= high:
                    number(n, f"{where}.{k}", integer=True, at_least=low, at_most=high)  # raises, naming it
        return merged


#: The largest generated team and obstacle count (a bound on the work, checked before
#: placing anything): more do not fit the built-in arenas.
MAX_COUNTS = {"pursuers": 32, "obstacles": 64, "evaders": 8}

#: Parameters every built-in takes: its replanning step ``dt`` and its ``sensing`` key
#: (docs/sensing.md), as a scenario file sets them, so a sweep can grid over them.
SHARED_PARAMS: dict[str, tuple[Any, str]] = {
    "dt": (None, "replanning step Δt [s]; none: the scenario's, 0.1 s or tunnel's 0.25 s"),
    "sensing_range": (None, "sensing.range R_s [m] (none: unlimited)"),
    "communication": (None, "sensing.communication: none, neighbours or multi-hop"),
    "evader_range": (None, "sensing.evader_range, the evaders' R_s [m] (none: sensing_range)"),
}

_OBSTACLES = (16, "number of random convex obstacles")

BUILTIN_SCENARIOS: dict[str, BuiltinScenario] = {
    spec.name: spec
    for spec in (
        BuiltinScenario(
            "fig5",
            "Fig. 5: 4 pursuers in [10,15]², 20 m arena, 19.8 m escape window, random obstacles per seed",
            {"obstacles": _OBSTACLES, "pursuers": (4, "number of pursuers")} | SHARED_PARAMS,
            seeded=True,
        ),
        BuiltinScenario(
            "open",
            "free space: pursuers and evader in [10,15]² of a 20 m arena (Fig. 6c-d), random per seed",
            {"pursuers": (4, "number of pursuers")} | SHARED_PARAMS,
            seeded=True,
        ),
        BuiltinScenario(
            "forest",
            "Fig. 3: 7 pursuers, 16 convex obstacles, evader not encircled at start",
            SHARED_PARAMS,
            seeded=False,
        ),
        BuiltinScenario(
            "forest-random",
            "Fig. 3 with a random forest per seed: 7 pursuers south-west of the evader, 16 random convex obstacles",
            {"obstacles": _OBSTACLES} | SHARED_PARAMS,
            seeded=True,
        ),
        BuiltinScenario(
            "large-world",
            "fig5's layout (4 pursuers in [10,15]², random obstacles) in a 100 m world; "
            "escape = leaving the 20 m arena",
            {"obstacles": _OBSTACLES, "pursuers": (4, "number of pursuers")} | SHARED_PARAMS,
            seeded=True,
        ),
        BuiltinScenario(
            "multi-fig5",
            "several evaders: pursuers and evaders random in [7,13]² of fig5's 20 m arena, random obstacles per seed",
            {"obstacles": _OBSTACLES, "pursuers": (8, "number of pursuers"), "evaders": (2, "number of evaders")}
            | SHARED_PARAMS,
            seeded=True,
        ),
        BuiltinScenario(
            "multi",
            "several evaders: 8 pursuers in the middle of a 20 m arena, 2 evaders, 16 convex obstacles",
            SHARED_PARAMS,
            seeded=False,
        ),
        BuiltinScenario(
            "tunnel",
            "Fig. 7: 8 m × 16 m hall with a 2 m corridor; 4 pursuers start at one side; hardware speeds",
            SHARED_PARAMS,
            seeded=False,
        ),
    )
}


def builtin_scenario(name: str, seed: int = 0, **params: Any) -> Scenario:
    """Build the built-in scenario ``name``; unknown names suggest the near ones."""
    if name not in BUILTIN_SCENARIOS:
        raise unknown_name("scenario", name, BUILTIN_SCENARIOS)
    return BUILTIN_SCENARIOS[name](seed, **params)
