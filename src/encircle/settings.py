"""One way to read settings: numbers, mappings and ``KEY=VALUE`` items.

Every configurable mapping (a scenario file and its ``uncertainty`` and ``mpc`` keys,
strategy parameters, experiment files) and every ``KEY=VALUE`` option goes through
these functions, so bad input reads the same everywhere: one line that starts with the
path of the offending item and, for a misspelt name, suggests the near ones::

    pursuers.speed: unknown key; did you mean 'max_speed'?
    oa-ecbvc.shrink_gain: expected a number, got 'abc'
    mpc.horizon_steps: expected an integer from 2 to 100, got 1
    --param obstacle: unknown parameter; did you mean 'obstacles'?

- :func:`number`: a finite number, optionally an integer and bounded.
- :func:`choice`: one of a few names.
- :func:`check_keys`: a mapping's keys against the allowed and the required ones.
- :func:`settings_from_dict`: a frozen settings dataclass from its mapping.
- :class:`~encircle.strict_yaml.StrictLoader`: YAML as files and values are read
  (:mod:`encircle.strict_yaml`): YAML 1.2's numbers (``1e-3``), a key given twice an
  error (:class:`~encircle.strict_yaml.DuplicateKeyError`).
- :func:`read_value`, :func:`parse_items`: ``KEY=VALUE`` items of the command line.
- :func:`update_settings`: ``KEY=VALUE`` items merged over current settings, parsed.
- :func:`route_params`: ``KEY=VALUE`` items routed to the scenario and the strategies.
"""

from __future__ import annotations

import contextlib
import math
import numbers
from collections.abc import Callable, Collection, Iterable, Mapping
from dataclasses import fields
from typing import Any, TypeVar

import yaml

from .errors import InputError, suggest

# The YAML reading has its own module; its names stay importable from here.
from .strict_yaml import (
    MAX_DEPTH,
    MAX_VALUES,
    DuplicateKeyError,
    StrictLoader,
    TooLargeError,
    check_bounded,
    huge_literal,
    load_yaml,
)

__all__ = [
    "MAX_DEPTH",
    "MAX_INTEGER",
    "MAX_VALUES",
    "DuplicateKeyError",
    "StrictLoader",
    "TooLargeError",
    "check_bounded",
    "check_keys",
    "choice",
    "huge_literal",
    "load_yaml",
    "number",
    "parse_items",
    "read_value",
    "route_params",
    "settings_from_dict",
    "update_settings",
]

T = TypeVar("T")


def number(
    value: Any,
    where: str,
    *,
    integer: bool = False,
    positive: bool = False,
    non_negative: bool = False,
    at_least: float | None = None,
    at_most: float | None = None,
    below: float | None = None,
    within: float | None = None,
    text: bool = False,
) -> Any:
    """``value`` as a float (an int with ``integer``), or an InputError naming ``where``.

    Booleans are not numbers, NaN and infinity are rejected, and an integer must be
    integral (``3.0`` gives 3). Bounds: ``positive`` (> 0), ``non_negative`` (≥ 0),
    ``at_least`` (≥), ``at_most`` (≤), ``below`` (<), ``within`` (absolute value ≤).
    ``text`` also reads numbers written as text (``"1.5"``).

    Every value has a range even without bounds: an integer fits 64 bits
    (|n| ≤ :data:`MAX_INTEGER`, what SQLite and numpy store), a float fits a double, so
    an integer literal past float range (``dt: 1000…0`` of 400 digits) is refused by
    name like ``1e400``.

    >>> number(3, "dt")
    3.0
    >>> number(-1, "dt", positive=True)
    Traceback (most recent call last):
    ...
    encircle.errors.InputError: dt: must be positive, got -1
    >>> number(1.5, "delay", integer=True, non_negative=True)
    Traceback (most recent call last):
    ...
    encircle.errors.InputError: delay: expected a non-negative integer, got 1.5
    >>> number(10**400, "dt")
    Traceback (most recent call last):
    ...
    encircle.errors.InputError: dt: out of range (an integer of 1,329 bits, past 64)
    """
    x = value
    if text and isinstance(x, str):
        with contextlib.suppress(ValueError):
            x = float(x)
    is_number = isinstance(x, numbers.Real) and not isinstance(x, bool)
    if is_number and isinstance(x, numbers.Integral) and abs(int(x)) > MAX_INTEGER:
        raise InputError(f"{where}: out of range (an integer of {int(x).bit_length():,} bits, past 64)")
    if within is not None:
        at_least = -within if at_least is None else max(at_least, -within)
        at_most = within if at_most is None else min(at_most, within)
    if integer:
        low, high = _integer_range(positive, non_negative, at_least, at_most, below)
        if (
            not is_number
            or not math.isfinite(x)
            or x != int(x)
            or (low is not None and x < low)
            or (high is not None and x > high)
        ):
            raise InputError(f"{where}: expected {_integer_kind(low, high)}, got {_shown(value)}")
        return int(x)
    if not is_number:
        raise InputError(f"{where}: expected a number, got {_shown(value)}")
    x = float(x)
    if not math.isfinite(x):
        raise InputError(f"{where}: must be finite, got {_shown(value)}")
    if positive and not x > 0:
        rule = "positive"
    elif non_negative and not x >= 0:
        rule = "non-negative"
    elif within is not None and not abs(x) <= within:
        raise InputError(f"{where}: out of range (at most {within:g} in absolute value), got {_shown(value)}")
    elif at_least is not None and not x >= at_least:
        rule = f"at least {at_least:g}"
    elif at_most is not None and not x <= at_most:
        rule = f"at most {at_most:g}"
    elif below is not None and not x < below:
        rule = f"below {below:g}"
    else:
        return x
    raise InputError(f"{where}: must be {rule}, got {_shown(value)}")


#: The largest integer magnitude :func:`number` accepts (64-bit signed: SQLite, numpy).
MAX_INTEGER = 2**63 - 1


def _shown(value: Any) -> str:
    """``repr(value)``, cut for a long value (a 400-digit integer, a huge list)."""
    text = repr(value) if not isinstance(value, (list, dict, tuple)) or len(value) < 20 else type(value).__name__
    return text if len(text) <= 60 else text[:57] + "..."


def _integer_range(positive, non_negative, at_least, at_most, below) -> tuple[int | None, int | None]:
    """The inclusive (lowest, highest) integer the bounds allow (None: unbounded)."""
    lows = [b for b in (at_least, 1 if positive else None, 0 if non_negative else None) if b is not None]
    highs = [b for b in (at_most, math.ceil(below) - 1 if below is not None else None) if b is not None]
    return (math.ceil(max(lows)) if lows else None), (math.floor(min(highs)) if highs else None)


def _integer_kind(low: int | None, high: int | None) -> str:
    """What an integer in [low, high] is called: 'a positive integer', 'an integer from 2 to 100', ..."""
    if low is not None and high is not None:
        return f"an integer from {low} to {high}"
    if high is not None:
        return f"an integer of at most {high}"
    if low is None:
        return "an integer"
    return {0: "a non-negative integer", 1: "a positive integer"}.get(low, f"an integer of at least {low}")


def choice(value: Any, where: str, choices: Collection[str]) -> str:
    """``value`` if it is one of ``choices``, else an InputError naming ``where``.

    >>> choice("osqpp", "solver", ("daqp", "osqp"))
    Traceback (most recent call last):
    ...
    encircle.errors.InputError: solver: expected 'daqp' or 'osqp', got 'osqpp'; did you mean 'osqp'?
    """
    if isinstance(value, str) and value in choices:
        return value
    near = suggest(value, choices) if isinstance(value, str) else ""
    listed = " or ".join(repr(c) for c in choices)
    raise InputError(f"{where}: expected {listed}, got {value!r}" + (near if near.startswith("; did") else ""))


def check_keys(d: Any, where: str, allowed: Iterable[str], required: Iterable[str] = (), what: str = "key") -> Any:
    """``d`` itself if it is a mapping with only ``allowed`` keys and every ``required``
    one; else an InputError naming the key (``where.KEY``; ``where`` "" is the top
    level) and suggesting near ones. ``what`` names the keys in the message ("key",
    "parameter")."""
    allowed = list(allowed)
    if not isinstance(d, Mapping):
        raise InputError(f"{where + ': ' if where else ''}expected a mapping, got {type(d).__name__}")
    for k in d:
        if k not in allowed:
            raise InputError(f"{_join(where, str(k))}: unknown {what}{suggest(str(k), allowed)}")
    for k in required:
        if k not in d:
            raise InputError(f"{_join(where, k)}: missing required {what}")
    return d


def _join(where: str, key: str) -> str:
    return f"{where}.{key}" if where else key


def settings_from_dict(cls: type[T], d: Any, where: str) -> T:
    """The frozen settings dataclass ``cls`` from the mapping ``d`` of its fields (``d``
    itself if it is one already); errors name ``where.KEY``.

    ``cls`` validates its own fields (``__post_init__`` raising InputError
    ``"FIELD: ..."``, with :func:`number` and :func:`choice`).
    """
    if isinstance(d, cls):
        return d
    check_keys(d, where, [f.name for f in fields(cls)])  # type: ignore[arg-type]
    try:
        return cls(**d)
    except InputError as e:
        raise InputError(f"{where}.{e}") from None


def read_value(text: str) -> Any:
    """One command-line value read as files are (:class:`StrictLoader`: ``3``, ``0.5``,
    ``1e-3``, ``true``, ``[1, 2]``, ``null``); text that is no YAML, the text itself.

    >>> read_value("16"), read_value("1e-3"), read_value("osqp"), read_value("[1, 2]")
    (16, 0.001, 'osqp', [1, 2])
    """
    try:
        value = load_yaml(text)
    except DuplicateKeyError as e:
        raise InputError(f"{_shown(text)}: {e}") from None
    except TooLargeError as e:
        raise InputError(str(e)) from None
    except yaml.YAMLError:
        return text.strip()
    return value


def parse_items(items: Iterable[str], option: str, form: str = "KEY=VALUE") -> dict[str, Any]:
    """``{KEY: value}`` of ``KEY=VALUE`` items (values read by :func:`read_value`; a
    later item wins); an item without ``=`` or key is an InputError naming ``option``.
    ``form`` names the expected shape in that message (``ROBOT=STEPS``).

    >>> parse_items(["horizon_steps=20", "solver=osqp"], "--mpc")
    {'horizon_steps': 20, 'solver': 'osqp'}
    """
    out: dict[str, Any] = {}
    for item in items:
        key, sep, text = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise InputError(f"{option}: expected {form}, got {item!r}")
        try:
            out[key] = read_value(text)
        except InputError as e:
            raise InputError(f"{option} {key}: {e}") from None
    return out


def update_settings(items: Iterable[str], current: Any, from_dict: Callable[[dict[str, Any]], T], option: str) -> T:
    """``KEY=VALUE`` items merged over the settings ``current`` (an object with
    ``to_dict``, or None for the defaults) and parsed by ``from_dict``, whose errors name
    the key (``uncertainty.delay``); ``current`` itself without items.

    >>> from encircle.world.uncertainty import uncertainty_from_dict
    >>> update_settings(["delay=2"], None, uncertainty_from_dict, "--uncertainty").delay
    2
    """
    items = list(items)
    if not items:
        return current
    values = dict(current.to_dict()) if current is not None else {}
    return from_dict(values | parse_items(items, option))


def route_params(
    items: Iterable[str], owners: Mapping[str, Mapping[str, Collection[str]]], option: str = "--param"
) -> dict[str, dict[str, dict[str, Any]]]:
    """Route ``KEY=VALUE`` items to the settings that take their keys.

    ``owners`` maps each group to its members and each member to the keys it takes,
    for example ``{"scenario": {"scenario": {"obstacles"}}, "pursuers": {"oa-ecbvc":
    {"shrink_gain", ...}, "oavc": {...}}, "evader": {"voronoi-centroid": {...}}}``.
    ``GROUP.KEY`` goes to every member of the group that takes ``KEY``,
    ``MEMBER.KEY`` to that member alone, and an unprefixed ``KEY`` to the members that
    take it, which must all be in one group (else it is ambiguous). Returns
    ``{group: {member: {key: value}}}`` with every member present.

    >>> owners = {"scenario": {"scenario": {"obstacles"}}, "pursuers": {"oa-ecbvc": {"shrink_gain"}}}
    >>> route_params(["obstacles=8", "oa-ecbvc.shrink_gain=1.5"], owners)
    {'scenario': {'scenario': {'obstacles': 8}}, 'pursuers': {'oa-ecbvc': {'shrink_gain': 1.5}}}
    """
    out: dict[str, dict[str, dict[str, Any]]] = {g: {m: {} for m in members} for g, members in owners.items()}
    group_of = {m: g for g, members in owners.items() for m in members}
    for key, value in parse_items(items, option).items():
        prefix, _, name = key.rpartition(".")
        if prefix in owners or prefix in group_of:
            group = prefix if prefix in owners else group_of[prefix]
            members = owners[group] if prefix in owners else {prefix: owners[group][prefix]}
            targets = [(group, m) for m, keys in members.items() if name in keys]
            if not targets:
                taken = set().union(*members.values()) if members else set()
                raise InputError(f"{option} {key}: {prefix} has no parameter {name!r}{suggest(name, taken)}")
        elif prefix:
            raise InputError(f"{option} {key}: unknown prefix {prefix!r}{suggest(prefix, {*owners, *group_of})}")
        else:
            groups = [g for g, members in owners.items() if any(key in keys for keys in members.values())]
            if not groups:
                every = {k for members in owners.values() for keys in members.values() for k in keys}
                raise InputError(f"{option} {key}: unknown parameter{suggest(key, every)}")
            if len(groups) > 1:
                raise InputError(f"{option} {key}: ambiguous, prefix it with {' or '.join(g + '.' for g in groups)}")
            targets = [(groups[0], m) for m, keys in owners[groups[0]].items() if key in keys]
        for group, member in targets:
            out[group][member][name] = value
    return out
