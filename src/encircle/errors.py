"""The one exception type for bad input, and helpers that suggest near names and check a mapping's keys."""

from __future__ import annotations

import difflib
from collections.abc import Iterable
from typing import Any

__all__ = ["InputError", "check_keys", "suggest", "unknown_name"]


class InputError(ValueError):
    """Bad user input: a scenario, a parameter or a name.

    The message names the offending item (``pursuers.positions[2]``, ``obstacles[4]``,
    a strategy name) and fits on one line; the CLI prints it and exits with status 2.
    """


def suggest(name: str, choices: Iterable[str]) -> str:
    """'; did you mean X?' for the closest choices, or a list of all of them."""
    choices = sorted(choices)
    near = difflib.get_close_matches(name, choices, n=3, cutoff=0.5)
    if near:
        return f"; did you mean {' or '.join(repr(c) for c in near)}?"
    return f"; choose from {', '.join(choices)}" if choices else ""


def unknown_name(kind: str, name: str, choices: Iterable[str]) -> InputError:
    return InputError(f"unknown {kind} {name!r}{suggest(name, choices)}")


def check_keys(d: Any, where: str, allowed: Iterable[str], required: Iterable[str] = ()) -> dict[str, Any]:
    """``d`` itself if it is a mapping with only ``allowed`` keys and every ``required``
    one; else an InputError naming ``where`` (``""``: the top level) or the key."""
    allowed = set(allowed)
    if not isinstance(d, dict):
        raise InputError(f"{where or 'scenario'}: expected a mapping, got {type(d).__name__}")
    for k in d:
        if k not in allowed:
            raise InputError(f"{_join(where, str(k))}: unknown key{suggest(str(k), allowed)}")
    for k in required:
        if k not in d:
            raise InputError(f"{_join(where, k)}: missing required key")
    return d


def _join(where: str, key: str) -> str:
    return f"{where}.{key}" if where else key
