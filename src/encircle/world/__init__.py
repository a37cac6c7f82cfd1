"""Scenarios: the arena, obstacles and both teams; validation; built-ins; files."""

from .builtin import BUILTIN_SCENARIOS, builtin_scenario
from .loader import load_scenario, read_mapping
from .scenario import DYNAMICS, Box, Scenario, Team, scenario_from_dict, validate

__all__ = [
    "BUILTIN_SCENARIOS",
    "DYNAMICS",
    "Box",
    "Scenario",
    "Team",
    "builtin_scenario",
    "load_scenario",
    "read_mapping",
    "scenario_from_dict",
    "validate",
]
