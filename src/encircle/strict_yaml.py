"""YAML as every file and command-line value is read: strictly, and bounded while it is read.

- :class:`StrictLoader`: yaml.SafeLoader reading YAML 1.2's numbers (``1e-3``), a key
  given twice an error (:class:`DuplicateKeyError`), and the document bounded while it
  is composed (:data:`MAX_VALUES`, :data:`MAX_DEPTH`: :class:`TooLargeError`).
- :func:`load_yaml`: text read by it and bounded (:func:`check_bounded`, which counts
  aliases by use); :func:`huge_literal` names Python's refusal of a huge integer.

:mod:`encircle.settings` reads ``KEY=VALUE`` items with it; :mod:`encircle.world.loader`
reads files.
"""

from __future__ import annotations

import re
import sys
from typing import Any

import yaml

__all__ = [
    "MAX_DEPTH",
    "MAX_VALUES",
    "DuplicateKeyError",
    "StrictLoader",
    "TooLargeError",
    "check_bounded",
    "huge_literal",
    "load_yaml",
]


class DuplicateKeyError(ValueError):
    """A mapping of a file gives ``key`` twice (``line``: where the second is, or None)."""

    def __init__(self, key: Any, line: int | None):
        self.key, self.line = key, line
        super().__init__(f"duplicate key {key!r}" + (f" (line {line})" if line else ""))


#: The most values (mappings, lists and scalars, aliases counted as often as they are
#: used) one file or one command-line value may hold. A scenario of a thousand
#: ten-vertex obstacles holds about 31,000.
MAX_VALUES = 100_000
#: The deepest nesting of mappings and lists a file or a command-line value may have.
MAX_DEPTH = 64


class TooLargeError(ValueError):
    """Data past :data:`MAX_VALUES` values or :data:`MAX_DEPTH` levels (the message says which)."""


def too_many_values() -> TooLargeError:
    return TooLargeError(f"more than {MAX_VALUES:,} values (YAML aliases expand to every use)")


def too_deep() -> TooLargeError:
    return TooLargeError(f"nested more than {MAX_DEPTH} levels deep")


def _base_loader() -> type:
    """yaml.SafeLoader's parts with libyaml's parser where PyYAML was built with it
    (about 3 times faster, so a bounded file is refused sooner) and Python's composer, so
    that :class:`StrictLoader` counts nodes as they are composed."""
    try:
        from yaml._yaml import CParser
    except ImportError:
        return yaml.SafeLoader

    class FastSafeLoader(yaml.composer.Composer, CParser, yaml.constructor.SafeConstructor, yaml.resolver.Resolver):
        def __init__(self, stream):
            CParser.__init__(self, stream)
            yaml.composer.Composer.__init__(self)
            yaml.constructor.SafeConstructor.__init__(self)
            yaml.resolver.Resolver.__init__(self)

    return FastSafeLoader


class StrictLoader(_base_loader()):  # type: ignore[misc]
    """yaml.SafeLoader refusing duplicate keys and reading ``1e-3`` as a float.

    The document is bounded while it is composed, before anything is built: past
    :data:`MAX_VALUES` nodes or :data:`MAX_DEPTH` levels it stops with
    :class:`TooLargeError` (a 2 MB file of a million values is refused after reading
    the first hundred thousand; aliases are counted once here and by use in
    :func:`check_bounded`)."""

    def __init__(self, stream):
        super().__init__(stream)
        self._nodes = 0
        self._depth = 0

    def compose_node(self, parent, index):
        self._nodes += 1
        if self._nodes > MAX_VALUES:
            raise too_many_values()
        self._depth += 1
        if self._depth > MAX_DEPTH:
            raise too_deep()
        try:
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def construct_mapping(self, node, deep=False):
        if isinstance(node, yaml.MappingNode):
            seen = set()
            for key_node, _ in node.value:
                if key_node.tag == "tag:yaml.org,2002:merge":
                    continue  # "<<:" merges may be overridden by the mapping's own keys
                key = self.construct_object(key_node, deep=True)
                try:
                    duplicate = key in seen
                except TypeError:  # unhashable: SafeLoader names it below
                    continue
                if duplicate:
                    raise DuplicateKeyError(key, key_node.start_mark.line + 1)
                seen.add(key)
        return super().construct_mapping(node, deep=deep)


# YAML 1.2's floats that YAML 1.1 (PyYAML) resolves as strings: an exponent without a
# dot or without a sign.
StrictLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$"),
    list("-+0123456789."),
)


def check_bounded(data: Any) -> None:
    """:class:`TooLargeError` unless ``data`` holds at most MAX_VALUES values, MAX_DEPTH
    deep; the walk stops at the first excess, so an alias bomb costs no more than the limit."""
    stack = [(data, 1)]
    count = 0
    while stack:
        value, depth = stack.pop()
        count += 1
        if count > MAX_VALUES:
            raise too_many_values()
        if depth > MAX_DEPTH:
            raise too_deep()
        if isinstance(value, dict):
            stack.extend((v, depth + 1) for v in value.values())
        elif isinstance(value, list):
            stack.extend((v, depth + 1) for v in value)


def load_yaml(text: str) -> Any:
    """``text`` read by :class:`StrictLoader` and bounded (:func:`check_bounded`): a
    :class:`TooLargeError` past the limits (libyaml's own nesting limit too), a
    :class:`DuplicateKeyError` or a ``yaml.YAMLError`` otherwise."""
    try:
        data = yaml.load(text, Loader=StrictLoader)
    except yaml.YAMLError as e:
        if "maximum nesting depth" in str(e):
            raise too_deep() from None
        raise
    except ValueError as e:
        raise huge_literal(e) from None
    check_bounded(data)
    return data


def huge_literal(e: ValueError) -> Exception:
    """:class:`TooLargeError` for Python's refusal to read an integer literal of more
    than 4,300 digits (``e`` itself for any other ValueError)."""
    if "integer string conversion" in str(e):
        return TooLargeError(f"an integer literal of more than {sys.get_int_max_str_digits():,} digits")
    return e
