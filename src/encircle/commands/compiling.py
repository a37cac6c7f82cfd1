"""The first run's notice: one line on stderr when numba starts compiling a kernel.

The kernels are compiled on first use and cached on disk (``cache=True``, in
``__pycache__`` or ``NUMBA_CACHE_DIR``). numba fires its ``numba:compile`` event only
on a cache miss, so listening for it is exact: a run whose kernels are all cached
prints nothing, a cold run prints :data:`NOTICE` once, before the first compilation.

The listener is registered as soon as numba is imported, never before: a command that
needs no kernel (``--help``, ``scenarios``, shell completion) does not import numba.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from importlib.machinery import ModuleSpec
    from types import ModuleType

__all__ = ["NOTICE", "announce_compilation"]

NOTICE = "compiling geometry kernels (first run only, cached afterwards)…"


class _AfterImport:
    """A finder on ``sys.meta_path`` that calls ``then()`` once, right after the module
    ``name`` is first executed (the spec and loader are the other finders')."""

    def __init__(self, name: str, then: Callable[[], None]) -> None:
        self.name = name
        self.then = then

    def find_spec(
        self, fullname: str, path: Sequence[str] | None, target: ModuleType | None = None
    ) -> ModuleSpec | None:
        if fullname != self.name:
            return None
        sys.meta_path.remove(self)  # one use
        for finder in sys.meta_path:
            find = getattr(finder, "find_spec", None)
            spec = find(fullname, path, target) if find is not None else None
            if spec is not None:
                break
        else:
            return None
        loader = spec.loader
        if loader is None or not hasattr(loader, "exec_module"):
            return spec
        execute = loader.exec_module
        then = self.then

        def exec_module(module: ModuleType) -> None:
            execute(module)
            then()

        loader.exec_module = exec_module  # type: ignore[method-assign]
        return spec


#: The registered listener, once numba is imported (None before).
_listener = None
_asked = False


def announce_compilation() -> None:
    """Print :data:`NOTICE` on stderr when this process first compiles a kernel
    (idempotent: one listener, one line, per process); if numba is not imported yet,
    the listener is registered when it is."""
    global _asked
    if _asked:
        return
    _asked = True
    if "numba" in sys.modules:
        _listen()
    else:
        sys.meta_path.insert(0, _AfterImport("numba", _listen))


def _notice_listener():
    """A ``numba.core.event.Listener`` that writes :data:`NOTICE` to stderr at the first
    compilation, then stays silent (``shown``)."""
    from numba.core import event

    class Notice(event.Listener):
        shown = False

        def on_start(self, ev: event.Event) -> None:
            if not self.shown:
                self.shown = True
                sys.stderr.write(NOTICE + "\n")
                sys.stderr.flush()

        def on_end(self, ev: event.Event) -> None:
            pass

    return Notice()


def _listen() -> None:
    global _listener
    from numba.core import event

    _listener = _notice_listener()
    event.register("numba:compile", _listener)
