"""The one exception type for bad input, the warnings, and the helpers that suggest near names.

Checking values, mappings and ``KEY=VALUE`` items is :mod:`encircle.settings`.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable

__all__ = [
    "MAX_MESSAGE",
    "EncircleWarning",
    "ErrorBoundWarning",
    "InputError",
    "NonFiniteStateError",
    "suggest",
    "unknown_name",
]


class InputError(ValueError):
    """Bad user input: a scenario, a parameter or a name.

    The message names the offending item (``pursuers.positions[2]``, ``obstacles[4]``,
    a strategy name) and fits on one line; the CLI prints it and exits with status 2.
    A message quoting a huge value is cut to :data:`MAX_MESSAGE` characters.
    """

    def __init__(self, message: object = ""):
        text = str(message)
        if len(text) > MAX_MESSAGE:
            text = text[: MAX_MESSAGE - 1] + "…"
        super().__init__(text)


#: The longest message an InputError keeps (the offending item is named first).
MAX_MESSAGE = 500


class NonFiniteStateError(InputError):
    """The simulated state stopped being finite (an overflow, a NaN): the inputs drive
    the robots beyond what floating point holds (a huge noise, gain or speed).

    ``quantity`` names the first non-finite item (``pursuers.positions[2]``), ``step``
    the sample k at which it became so (time ``k·Δt``).
    """

    def __init__(self, quantity: str, step: int, time: float, value: object):
        self.quantity, self.step, self.time = quantity, step, time
        super().__init__(
            f"the state became non-finite at step {step} (t = {time:g} s): {quantity} is {value}; "
            "an input (noise, a gain, dt) is too large for the scene"
        )


class EncircleWarning(UserWarning):
    """Input that runs but probably not as meant; the CLI prints ``warning: ...`` (one line)."""


class ErrorBoundWarning(EncircleWarning):
    """A declared ``uncertainty.error_bound`` smaller than the error the noise and the
    delay can add: the inflated radii no longer absorb it, and robots may collide."""


def suggest(name: str, choices: Iterable[str], list_all: bool = True) -> str:
    """'; did you mean X?' for the closest choices, or (``list_all``) a list of all of them."""
    choices = sorted(choices)
    near = difflib.get_close_matches(name, choices, n=3, cutoff=0.5)
    if near:
        return f"; did you mean {' or '.join(repr(c) for c in near)}?"
    return f"; choose from {', '.join(choices)}" if choices and list_all else ""


def unknown_name(kind: str, name: str, choices: Iterable[str]) -> InputError:
    return InputError(f"unknown {kind} {name!r}{suggest(name, choices)}")
