"""User text (scenario and experiment names, descriptions, paths) made safe for each
place it is shown.

A name comes from a file anyone may write, so it can hold rich markup (``[/]``),
terminal escape codes, HTML (``<!--<script>``) or a Markdown table's ``|``. Every
renderer passes it through the one function for its medium:

=========================  ===================================================
:func:`printable`          the terminal: control characters (and bidi overrides)
                           shown as ``\\x1b``-style escapes instead of obeyed
:func:`markup`             rich: :func:`printable`, then ``rich.markup.escape``
:func:`markdown_cell`      a Markdown table cell: ``|`` escaped, HTML escaped,
                           no line breaks
:func:`script_json`        JSON embedded in an HTML ``<script>`` element:
                           ``<``, ``>``, ``&`` written as ``\\u003c`` ...
:func:`output_json`        ``--json`` output: always valid JSON, a non-finite
                           number as ``null`` and named under ``non_finite``
                           (:func:`input_json` reads it back)
=========================  ===================================================
"""

from __future__ import annotations

import html
import json
import math
import re
from typing import Any

__all__ = ["input_json", "markdown_cell", "markup", "output_json", "printable", "script_json"]

# C0 and C1 control characters, DEL, and the bidirectional overrides and isolates
# (U+202A–U+202E, U+2066–U+2069) that reorder what a terminal shows.
_CONTROL = re.compile("[\x00-\x1f\x7f-\x9f\u202a-\u202e\u2066-\u2069]")


def _escaped(m: re.Match) -> str:
    c = ord(m.group())
    return f"\\x{c:02x}" if c < 0x100 else f"\\u{c:04x}"


def printable(text: Any) -> str:
    """``str(text)`` with every control character written as its escape.

    >>> printable("evil\\x1b[31m red\\n")
    'evil\\\\x1b[31m red\\\\x0a'
    """
    return _CONTROL.sub(_escaped, str(text))


def markup(text: Any) -> str:
    """``text`` for a rich string or table cell: printable and markup escaped.

    >>> markup("results [/] final")
    'results \\\\[/] final'
    """
    from rich.markup import escape

    return escape(printable(text))


def markdown_cell(text: Any) -> str:
    """``text`` for one cell of a Markdown table: HTML escaped, ``|`` escaped, one line.

    >>> markdown_cell("a | <b>")
    'a \\\\| &lt;b&gt;'
    """
    return html.escape(printable(text), quote=False).replace("|", "\\|")


_SCRIPT_UNSAFE = {"<": "\\u003c", ">": "\\u003e", "&": "\\u0026", "\u2028": "\\u2028", "\u2029": "\\u2029"}


def script_json(data: Any) -> str:
    """``data`` as compact JSON safe inside an HTML ``<script>`` element: no ``<``, ``>``
    or ``&`` (so no ``</script>``, ``<!--`` or entity can change how the page parses);
    NaN and infinity are refused (``allow_nan=False``).

    >>> script_json({"name": "</script><!--"})
    '{"name":"\\\\u003c/script\\\\u003e\\\\u003c!--"}'
    """
    text = json.dumps(data, separators=(",", ":"), allow_nan=False)
    return re.sub("[<>&\u2028\u2029]", lambda m: _SCRIPT_UNSAFE[m.group()], text)


def _finite(data: Any, path: str, found: dict[str, str]) -> Any:
    if isinstance(data, float) and not math.isfinite(data):
        found[path or "."] = repr(data)
        return None
    if isinstance(data, dict):
        return {k: _finite(v, f"{path}.{k}" if path else str(k), found) for k, v in data.items()}
    if isinstance(data, (list, tuple)):
        return [_finite(v, f"{path}[{i}]", found) for i, v in enumerate(data)]
    return data


def output_json(data: Any, indent: int | None = None) -> str:
    """``data`` as strict JSON (no ``NaN`` or ``Infinity``, which JSON does not have),
    one line unless ``indent`` is given: each non-finite float becomes ``null``, and a
    top-level mapping gains ``non_finite``, {key path: ``'nan'``, ``'inf'`` or
    ``'-inf'``}, naming them.

    >>> output_json({"d_mo": float("inf"), "steps": [1.5, float("nan")]})
    '{"d_mo": null, "steps": [1.5, null], "non_finite": {"d_mo": "inf", "steps[1]": "nan"}}'
    """
    found: dict[str, str] = {}
    clean = _finite(data, "", found)
    if found and isinstance(clean, dict):
        clean["non_finite"] = found
    return json.dumps(clean, allow_nan=False, indent=indent)


def input_json(text: str) -> Any:
    """What :func:`output_json` wrote, with the numbers named under ``non_finite`` put
    back (as floats) and that key removed.

    >>> input_json(output_json({"d_mo": float("inf"), "steps": [1.5, float("nan")]}))
    {'d_mo': inf, 'steps': [1.5, nan]}
    """
    data = json.loads(text)
    named = data.pop("non_finite", None) if isinstance(data, dict) else None
    for path, value in (named or {}).items():
        parts = [int(p[1:-1]) if p.startswith("[") else p for p in re.findall(r"\[\d+\]|[^.\[\]]+", path)]
        node = data
        for part in parts[:-1]:
            node = node[part]
        node[parts[-1]] = float(value)
    return data
