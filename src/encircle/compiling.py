"""The first run's notice: one line on stderr when numba starts compiling a kernel.

The kernels are compiled on first use and cached on disk (``cache=True``, in
``__pycache__`` or ``NUMBA_CACHE_DIR``). numba fires its ``numba:compile`` event only
on a cache miss, so listening for it is exact: a run whose kernels are all cached
prints nothing, a cold run prints :data:`NOTICE` once, before the first compilation.

The listener is registered as soon as numba is imported, never before: a command that
needs no kernel (``--help``, ``scenarios``, shell completion) does not import numba.

Worker processes (``sweep --jobs N``, ``compare``) read and write the same cache: they
inherit ``NUMBA_CACHE_DIR`` or find the kernels' ``__pycache__`` as the driver does. Their
standard error is ``/dev/null`` (:mod:`encircle.experiments.pool`), so a worker that
compiles tells the driver instead: :func:`relay_from_workers`, called by the driver
before it starts a pool, opens a named pipe that the environment names to every process
of the pool, and :func:`relay_compilation`, called in each of them, writes one byte to it
at that process's first compilation. The driver prints :data:`NOTICE` for the first byte
unless it has already: one line per command, however many processes compile.
"""

from __future__ import annotations

import atexit
import os
import shutil
import sys
import tempfile
import threading
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from importlib.machinery import ModuleSpec
    from types import ModuleType

__all__ = ["NOTICE", "RELAY_ENV", "announce_compilation", "relay_compilation", "relay_from_workers"]

NOTICE = "compiling geometry kernels (first run only, cached afterwards)…"

#: The environment variable naming the driver's named pipe to its pool's processes.
RELAY_ENV = "ENCIRCLE_COMPILE_RELAY"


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
_shown = threading.Lock()  # taken by the one print of NOTICE in this process, never released
_relay_path: str | None = None
_relaying = False


def _show_notice() -> None:
    """Print :data:`NOTICE` on stderr, the first time only (this process's compilation or a worker's)."""
    if _shown.acquire(blocking=False):
        sys.stderr.write(NOTICE + "\n")
        sys.stderr.flush()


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
                _show_notice()

        def on_end(self, ev: event.Event) -> None:
            pass

    return Notice()


def _listen() -> None:
    global _listener
    from numba.core import event

    _listener = _notice_listener()
    event.register("numba:compile", _listener)


def relay_from_workers() -> None:
    """In a driver that announces compilation (:func:`announce_compilation`), before it
    starts worker processes: open the named pipe its workers report their first
    compilation on (module docstring) and name it in :data:`RELAY_ENV`, which they
    inherit. Once per process; nothing where compilation is not announced, or on a
    system without named pipes."""
    global _relay_path
    if not _asked or _relay_path is not None or not hasattr(os, "mkfifo"):
        return
    where = tempfile.mkdtemp(prefix="encircle-compiling-")
    path = os.path.join(where, "relay")
    os.mkfifo(path, 0o600)
    reader = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
    writer = os.open(path, os.O_WRONLY)  # held open: a read waits for a worker instead of meeting end of file
    os.set_blocking(reader, True)

    def listen() -> None:
        while os.read(reader, 1):
            _show_notice()

    def close() -> None:
        os.close(writer)  # the last writer unless a worker outlives this process: listen() ends,
        thread.join(timeout=1.0)  # after printing for a byte still in the pipe
        shutil.rmtree(where, ignore_errors=True)

    thread = threading.Thread(target=listen, name="encircle-compile-relay", daemon=True)
    thread.start()
    atexit.register(close)
    _relay_path = path
    os.environ[RELAY_ENV] = path


def relay_compilation() -> None:
    """In a worker process: at its first compilation, tell the driver named by
    :data:`RELAY_ENV` (:func:`relay_from_workers`); nothing if it names none.
    Idempotent, and inherited by a process forked from one that called it."""
    global _relaying
    path = os.environ.get(RELAY_ENV)
    if _relaying or not path:
        return
    _relaying = True
    from numba.core import event

    class Relay(event.Listener):
        told = False

        def on_start(self, ev: event.Event) -> None:
            if self.told:
                return
            self.told = True
            try:  # non-blocking: a driver that is gone (no reader) is not waited for
                fd = os.open(path, os.O_WRONLY | os.O_NONBLOCK)
            except OSError:
                return
            try:
                os.write(fd, b"c")
            except OSError:
                pass
            finally:
                os.close(fd)

        def on_end(self, ev: event.Event) -> None:
            pass

    event.register("numba:compile", Relay())
