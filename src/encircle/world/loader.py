"""Load a scenario by built-in name or from a YAML / JSON / TOML file.

Files are read strictly: a key given twice in one mapping is an error naming it (YAML
and JSON would silently keep the last; TOML refuses it itself), and YAML numbers in
exponent form without a dot or an exponent sign (``1e-3``, ``2E5``, which YAML 1.1
leaves as text) read as numbers, as YAML 1.2 and JSON read them. A file's data is
bounded before anything reads it: at most :data:`MAX_VALUES` values once YAML aliases are
expanded (a 1 KB alias "bomb" expands to billions) and :data:`MAX_DEPTH` levels of
nesting.
"""

from __future__ import annotations

import json
import tomllib
from pathlib import Path
from typing import TYPE_CHECKING, Any

import yaml

from ..errors import InputError, unknown_name
from ..settings import DuplicateKeyError, StrictLoader
from .catalogue import BUILTIN_SCENARIOS, builtin_scenario

if TYPE_CHECKING:
    from .scenario import Scenario

__all__ = ["MAX_DEPTH", "MAX_VALUES", "load_scenario", "parse_mapping", "read_mapping"]

#: The most values (mappings, lists and scalars, aliases counted as often as they are
#: used) a scenario or experiment file may hold.
MAX_VALUES = 1_000_000
#: The deepest nesting of mappings and lists a file may have.
MAX_DEPTH = 64


def _json_object(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in pairs:
        if k in out:
            raise DuplicateKeyError(k, None)
        out[k] = v
    return out


def read_mapping(path: str | Path) -> Any:
    """Read a YAML (default), JSON or TOML file into Python data; InputError on failure
    (a duplicate key too, named)."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as e:
        raise InputError(f"{path}: cannot read ({e.strerror if isinstance(e, OSError) else e})") from None
    return parse_mapping(text, path.suffix, path)


def parse_mapping(text: str, suffix: str, where: str | Path) -> Any:
    """:func:`read_mapping` of ``text`` in the format of file extension ``suffix``
    (``.toml``, ``.json``, else YAML); errors name ``where``."""
    path = where
    try:
        if suffix.lower() == ".toml":
            data = tomllib.loads(text)
        elif suffix.lower() == ".json":
            data = json.loads(text, object_pairs_hook=_json_object)
        else:
            data = yaml.load(text, Loader=StrictLoader)  # a SafeLoader
    except DuplicateKeyError as e:
        raise InputError(f"{path}: {e}") from None
    except RecursionError:
        raise InputError(f"{path}: nested more than {MAX_DEPTH} levels deep") from None
    except (yaml.YAMLError, json.JSONDecodeError, tomllib.TOMLDecodeError) as e:
        first = str(e).strip().splitlines()
        raise InputError(f"{path}: malformed file ({' '.join(s.strip() for s in first[:3])})") from None
    _check_bounded(data, path)
    return data


def _check_bounded(data: Any, path: str | Path) -> None:
    """InputError unless ``data`` holds at most MAX_VALUES values, MAX_DEPTH deep; the walk
    stops at the first excess, so an alias bomb costs no more than the limit."""
    stack = [(data, 1)]
    count = 0
    while stack:
        value, depth = stack.pop()
        count += 1
        if count > MAX_VALUES:
            raise InputError(f"{path}: more than {MAX_VALUES:,} values (YAML aliases expand to every use)")
        if depth > MAX_DEPTH:
            raise InputError(f"{path}: nested more than {MAX_DEPTH} levels deep")
        if isinstance(value, dict):
            stack.extend((v, depth + 1) for v in value.values())
        elif isinstance(value, list):
            stack.extend((v, depth + 1) for v in value)


def load_scenario(spec: str | Path, seed: int = 0, **params: Any) -> Scenario:
    """A built-in scenario by name (``forest``, ``fig5``, ...), a scenario file, or a
    scenario the package ships (``scenarios/arena``, see :mod:`encircle.recipes`; a
    file at that path wins).

    ``params`` go to the built-in's factory (``obstacles=32`` for ``fig5``); files take
    none. Raises InputError naming the bad item.
    """
    from ..recipes import find_recipe, near_recipes, recipes

    spec_s = str(spec)
    if spec_s in BUILTIN_SCENARIOS:
        return builtin_scenario(spec_s, seed, **params)
    path = Path(spec_s)
    if not path.exists():  # a file there wins over a shipped scenario of that name
        shipped = find_recipe(spec_s, "scenario")
        if shipped is None and (path.suffix or "/" in spec_s):
            raise InputError(f"{spec_s}: no such file{near_recipes(spec_s, 'scenario')}")
        if shipped is None:
            names = [*BUILTIN_SCENARIOS, *(r.name for r in recipes().values() if r.kind == "scenario")]
            raise unknown_name("scenario", spec_s, names)
        path = shipped.path
    if params:
        raise InputError(f"scenario parameter {next(iter(params))}: scenario files take no parameters")
    data = read_mapping(path)  # its errors name the file already
    from .scenario import scenario_from_dict  # here: reading a mapping needs no numpy

    try:
        return scenario_from_dict(data, default_name=path.stem)
    except InputError as e:
        raise InputError(f"{path.name}: {e}") from None
