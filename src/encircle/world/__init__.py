"""Scenarios: the arena, obstacles and both teams; validation; built-ins; files.

Each name is imported from its module on first use (PEP 562): the built-ins' catalogue
(:mod:`encircle.world.catalogue`) is read without numpy, for the command line.
"""

import typing as _typing

from ..lazy import lazy_names as _lazy_names

#: Each public name and the module that defines it.
_SOURCES = {
    "BUILTIN_SCENARIOS": "encircle.world.catalogue",
    "DYNAMICS": "encircle.world.scenario",
    "Box": "encircle.world.scenario",
    "Scenario": "encircle.world.scenario",
    "Team": "encircle.world.scenario",
    "builtin_scenario": "encircle.world.catalogue",
    "load_scenario": "encircle.world.loader",
    "read_mapping": "encircle.world.loader",
    "scenario_from_dict": "encircle.world.parsing",
    "validate": "encircle.world.scenario",
}

__all__ = sorted(_SOURCES)

if _typing.TYPE_CHECKING:  # the same names, for type checkers and editors
    from .catalogue import BUILTIN_SCENARIOS, builtin_scenario  # noqa: F401
    from .loader import load_scenario, read_mapping  # noqa: F401
    from .parsing import scenario_from_dict  # noqa: F401
    from .scenario import DYNAMICS, Box, Scenario, Team, validate  # noqa: F401


__getattr__, __dir__ = _lazy_names(__name__, _SOURCES)
