"""The first run's notice: one line on stderr when numba starts compiling a kernel.

The kernels are compiled on first use and cached on disk (``cache=True``, in
``__pycache__`` or ``NUMBA_CACHE_DIR``). numba fires its ``numba:compile`` event only
on a cache miss, so listening for it is exact: a run whose kernels are all cached
prints nothing, a cold run prints :data:`NOTICE` once, before the first compilation.
"""

from __future__ import annotations

import sys

from numba.core import event

__all__ = ["NOTICE", "announce_compilation"]

NOTICE = "compiling geometry kernels (first run only, cached afterwards)…"


class _Notice(event.Listener):
    """Writes :data:`NOTICE` to stderr at the first compilation, then stays silent."""

    def __init__(self) -> None:
        self.shown = False

    def on_start(self, ev: event.Event) -> None:
        if not self.shown:
            self.shown = True
            sys.stderr.write(NOTICE + "\n")
            sys.stderr.flush()

    def on_end(self, ev: event.Event) -> None:
        pass


_listener: _Notice | None = None


def announce_compilation() -> None:
    """Print :data:`NOTICE` on stderr when this process first compiles a kernel
    (idempotent: one listener, one line, per process)."""
    global _listener
    if _listener is None:
        _listener = _Notice()
        event.register("numba:compile", _listener)
