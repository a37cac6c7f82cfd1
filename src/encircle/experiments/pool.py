"""The local worker pool of ``sweep --jobs N`` and ``compare``: workers that die with their driver.

The pool forks its workers from a fork server (forkserver where available, which has
imported the simulator once: :mod:`encircle.experiments._warm`), so a worker's parent
is the fork server and the fork server's parent is the driver. When the driver dies,
by any signal, even ``kill -9`` which no cleanup handler sees:

- the fork server and each worker asked the kernel to kill them when their parent
  dies (Linux ``prctl(PR_SET_PDEATHSIG, SIGKILL)``, :func:`die_with_parent`), so the
  fork server goes with the driver and the workers with the fork server;
- each worker also watches a pipe whose only writer is the driver: it reads end of
  file when the driver is gone (on every system), and exits;
- none holds the driver's standard output or error: the fork server and the workers
  point theirs at ``/dev/null`` first (a worker's trial never prints; its errors come
  back as data), so a supervisor reading the driver's output to its end
  (``subprocess.run(capture_output=True)``, a CI job, a scheduler) sees it end with
  the driver, and is not left waiting on an orphaned worker. The compile notice of a
  worker that compiles is the driver's to print, once per command
  (:mod:`encircle.compiling`).

``os.kill(pid, 0)`` is not used: it succeeds on a dead driver its parent has not
reaped yet (a zombie), which is exactly the state a supervisor blocked on the pipes
leaves it in.
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import threading
from collections import deque
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from typing import Any

from .trials import TrialSpec

__all__ = ["DRIVER_ENV", "die_with_parent", "quiet_stdio", "worker_pool"]

#: The environment variable naming the driver's pid to the fork server it starts.
DRIVER_ENV = "ENCIRCLE_POOL_DRIVER"
_PR_SET_PDEATHSIG = 1


def die_with_parent() -> bool:
    """Ask the kernel to SIGKILL this process when its parent dies (Linux prctl);
    False where that is not available (other systems rely on the pipe)."""
    if not sys.platform.startswith("linux"):
        return False
    import ctypes

    try:
        libc = ctypes.CDLL(None, use_errno=True)
        return libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0) == 0
    except (OSError, AttributeError):  # pragma: no cover - a libc without prctl
        return False


def quiet_stdio() -> None:
    """Point this process's standard input, output and error at ``/dev/null`` (so it
    holds no pipe of whoever started the driver)."""
    null = os.open(os.devnull, os.O_RDWR)
    for fd in (0, 1, 2):
        os.dup2(null, fd)
    os.close(null)


def _watch_driver(watch: Any) -> None:
    with contextlib.suppress(EOFError, OSError):
        watch.recv_bytes()  # the driver never writes: this returns at end of file, when it is gone
    os._exit(3)


def _worker_init(watch: Any, writer: Any = None) -> None:
    """Pool workers leave Ctrl-C to the driver and exit when the driver is gone
    (module docstring). ``writer``: the pipe's writing end a forked worker inherited,
    closed so that only the driver holds it."""
    from ..compiling import relay_compilation

    if writer is not None:
        writer.close()
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    die_with_parent()
    quiet_stdio()
    relay_compilation()  # this worker's stderr is gone: its first compilation is the driver's to announce
    threading.Thread(target=_watch_driver, args=(watch,), daemon=True).start()


def _context(start_method: str = "forkserver"):
    import multiprocessing as mp

    if start_method == "fork":
        return mp.get_context("fork")
    if "forkserver" in mp.get_all_start_methods():
        # The fork server, started by this process on first use, dies with it: _warm reads this.
        os.environ[DRIVER_ENV] = str(os.getpid())
        ctx = mp.get_context("forkserver")
        # Workers fork from a server that has imported the simulator and run a trial once.
        ctx.set_forkserver_preload(["encircle.experiments._warm"])
        return ctx
    return mp.get_context("spawn")  # pragma: no cover


@contextmanager
def worker_pool(jobs: int, start_method: str = "forkserver") -> Iterator[Any]:
    """A ``ProcessPoolExecutor`` of ``jobs`` workers that die with this process (module
    docstring); shut down (waiting for its workers) on leaving. ``start_method``:
    ``forkserver`` (warm workers; a script must guard its entry point with
    ``if __name__ == "__main__":``) or ``fork`` (workers are copies of this process:
    no guard needed, and strategies registered at run time are there)."""
    from concurrent.futures import ProcessPoolExecutor

    from ..compiling import relay_from_workers

    relay_from_workers()  # before any worker or fork server starts: they inherit its name
    ctx = _context(start_method)
    watch, keep = ctx.Pipe(duplex=False)  # the workers read; only this process holds the writer
    initargs = (watch, keep if ctx.get_start_method() == "fork" else None)
    pool = ProcessPoolExecutor(jobs, mp_context=ctx, initializer=_worker_init, initargs=initargs)
    try:
        yield pool
    finally:
        pool.shutdown(wait=True, cancel_futures=True)
        watch.close()
        keep.close()


class _Pending:
    """The trials still to submit: those given back (``appendleft``) first, then the rest
    of ``specs``, drawn only when needed (drawing one claims it,
    :func:`~encircle.experiments.sweep.run_sweep`)."""

    def __init__(self, specs: Iterable[TrialSpec]):
        self._rest = iter(specs)
        self._front: deque[TrialSpec] = deque()

    def __bool__(self) -> bool:
        if not self._front:
            spec = next(self._rest, None)
            if spec is None:
                return False
            self._front.append(spec)
        return True

    def first(self) -> TrialSpec:
        assert self, "first() of no trial"
        return self._front[0]

    def popleft(self) -> TrialSpec:
        assert self, "popleft() of no trial"
        return self._front.popleft()

    def appendleft(self, spec: TrialSpec) -> None:
        self._front.appendleft(spec)
