"""Load a scenario by built-in name or from a YAML / JSON / TOML file.

Files are read strictly: a key given twice in one mapping is an error naming it (YAML
and JSON would silently keep the last; TOML refuses it itself), and YAML numbers in
exponent form without a dot or an exponent sign (``1e-3``, ``2E5``, which YAML 1.1
leaves as text) read as numbers, as YAML 1.2 and JSON read them. A file is read only if
it is a regular file of at most :data:`MAX_FILE_BYTES` (:mod:`encircle.reading`), and its
data is bounded while it is parsed: at most :data:`MAX_VALUES` values once YAML aliases
are expanded (a 1 KB alias "bomb" expands to billions) and :data:`MAX_DEPTH` levels of
nesting (:class:`encircle.strict_yaml.StrictLoader` counts YAML nodes as it composes them).
"""

from __future__ import annotations

import json
import tomllib
from pathlib import Path
from typing import TYPE_CHECKING, Any

import yaml

from ..errors import InputError, unknown_name
from ..reading import read_text
from ..strict_yaml import (
    MAX_DEPTH,
    MAX_VALUES,
    DuplicateKeyError,
    TooLargeError,
    check_bounded,
    huge_literal,
    load_yaml,
)
from .catalogue import BUILTIN_SCENARIOS, builtin_scenario

if TYPE_CHECKING:
    from .scenario import Scenario

__all__ = ["MAX_DEPTH", "MAX_FILE_BYTES", "MAX_VALUES", "load_scenario", "parse_mapping", "read_mapping"]

#: The largest scenario or experiment file read [bytes].
MAX_FILE_BYTES = 4 * 2**20


def _json_object(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in pairs:
        if k in out:
            raise DuplicateKeyError(k, None)
        out[k] = v
    return out


def read_mapping(path: str | Path, what: str = "scenario file") -> Any:
    """Read a YAML (default), JSON or TOML file into Python data; InputError on failure
    (a duplicate key too, named). The file is read through :func:`encircle.reading.read_text`
    (a regular file of at most :data:`MAX_FILE_BYTES`); ``what`` names it in messages."""
    path = Path(path)
    text = read_text(path, what=what, max_bytes=MAX_FILE_BYTES)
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
            return load_yaml(text)  # a SafeLoader, bounded while composed
        check_bounded(data)
    except (DuplicateKeyError, TooLargeError) as e:
        raise InputError(f"{path}: {e}") from None
    except RecursionError:
        raise InputError(f"{path}: nested more than {MAX_DEPTH} levels deep") from None
    except (yaml.YAMLError, json.JSONDecodeError, tomllib.TOMLDecodeError) as e:
        first = str(e).strip().splitlines()
        raise InputError(f"{path}: malformed file ({' '.join(s.strip() for s in first[:3])})") from None
    except ValueError as e:  # an integer literal of thousands of digits
        raise InputError(f"{path}: {huge_literal(e)}") from None
    return data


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
    from .parsing import scenario_from_dict  # here: reading a mapping needs no numpy

    try:
        return scenario_from_dict(data, default_name=path.stem)
    except InputError as e:
        raise InputError(f"{path.name}: {e}") from None
