"""Load a scenario by built-in name or from a YAML / JSON / TOML file."""

from __future__ import annotations

import json
import tomllib
from pathlib import Path
from typing import Any

import yaml

from ..errors import InputError, unknown_name
from .builtin import BUILTIN_SCENARIOS, builtin_scenario
from .scenario import Scenario, scenario_from_dict

__all__ = ["load_scenario", "read_mapping"]


def read_mapping(path: str | Path) -> Any:
    """Read a YAML (default), JSON or TOML file into Python data; InputError on failure."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as e:
        raise InputError(f"{path}: cannot read ({e.strerror if isinstance(e, OSError) else e})") from None
    try:
        if path.suffix.lower() == ".toml":
            return tomllib.loads(text)
        if path.suffix.lower() == ".json":
            return json.loads(text)
        return yaml.safe_load(text)
    except (yaml.YAMLError, json.JSONDecodeError, tomllib.TOMLDecodeError) as e:
        first = str(e).strip().splitlines()
        raise InputError(f"{path}: malformed file ({' '.join(s.strip() for s in first[:3])})") from None


def load_scenario(spec: str | Path, seed: int = 0, **params: Any) -> Scenario:
    """A built-in scenario by name (``forest``, ``fig5``, ...) or a scenario file.

    ``params`` go to the built-in's factory (``obstacles=32`` for ``fig5``); files take
    none. Raises InputError naming the bad item.
    """
    spec_s = str(spec)
    if spec_s in BUILTIN_SCENARIOS:
        return builtin_scenario(spec_s, seed, **params)
    path = Path(spec_s)
    if not path.exists():
        if path.suffix or "/" in spec_s:
            raise InputError(f"{spec_s}: no such file")
        raise unknown_name("scenario", spec_s, BUILTIN_SCENARIOS)
    if params:
        raise InputError(f"scenario parameter {next(iter(params))}: scenario files take no parameters")
    try:
        return scenario_from_dict(read_mapping(path), default_name=path.stem)
    except InputError as e:
        raise InputError(f"{path.name}: {e}") from None
