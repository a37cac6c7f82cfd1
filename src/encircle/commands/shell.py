"""What the commands share for the shell: the examples closing each ``--help``, and
completion of scenario and strategy names (click's shell completion, see the README).

Completion runs in a fresh process on every key press, so the name lists are read only
when asked for, from the catalogues (:mod:`encircle.world.catalogue`, the strategy
registry), which import no numpy.
"""

from __future__ import annotations

import os

from click.shell_completion import CompletionItem

__all__ = [
    "complete_evader",
    "complete_pursuer",
    "complete_pursuer_list",
    "complete_scenario",
    "examples",
]


def examples(*lines: str) -> str:
    """A click ``epilog`` listing example command lines, kept verbatim (``\\b``)."""
    return "\b\nExamples:\n" + "\n".join(f"  {line}" for line in lines)


def _strategy_names(side: str) -> list[str]:
    from ..strategies.base import strategy_names

    return list(strategy_names(side))


def complete_scenario(ctx, param, incomplete: str) -> list[CompletionItem]:
    """The built-in scenario names starting with ``incomplete``; files otherwise."""
    from ..world.catalogue import BUILTIN_SCENARIOS

    names = [CompletionItem(name) for name in sorted(BUILTIN_SCENARIOS) if name.startswith(incomplete)]
    if names and os.sep not in incomplete:
        return names
    return [CompletionItem(incomplete, type="file")]


def complete_pursuer(ctx, param, incomplete: str) -> list[CompletionItem]:
    """Registered pursuer strategy names starting with ``incomplete``."""
    return [CompletionItem(n) for n in _strategy_names("pursuer") if n.startswith(incomplete)]


def complete_evader(ctx, param, incomplete: str) -> list[CompletionItem]:
    """Registered evader strategy names starting with ``incomplete``."""
    return [CompletionItem(n) for n in _strategy_names("evader") if n.startswith(incomplete)]


def complete_pursuer_list(ctx, param, incomplete: str) -> list[CompletionItem]:
    """The last name of a comma-separated pursuer list (``oa-ecbvc,oa`` → ``oa-ecbvc,oavc``)."""
    head, _, last = incomplete.rpartition(",")
    prefix = head + "," if head else ""
    done = set(head.split(",")) if head else set()
    return [
        CompletionItem(prefix + n) for n in _strategy_names("pursuer") if n.startswith(last) and n not in done
    ]

