"""Run an experiment's trials in parallel and store each one as it finishes.

The driver (this process) owns the database: workers only run trials
(:func:`execute`, which never raises: a trial that raises comes back as a ``failed``
outcome with its error) and the driver commits each outcome on its own. Trials whose key
is already stored are skipped, so re-running after a crash finishes the rest. Each trial
is claimed in the store just before it is handed to an executor
(:meth:`~encircle.experiments.store.ResultStore.claim`), so two sweeps on one database
share the work instead of both running every trial, and a ``kill -9``'d sweep's claims
are taken over by the next one. The executors draw their trials lazily, one at a time.

Executors
---------
``jobs == 1`` and no scheduler
    in this process, one trial after another.
``jobs > 1``
    a local process pool (forkserver where available) whose workers die with the driver
    and hold none of its output (:mod:`encircle.experiments.pool`). If a worker dies
    (kill -9, a crash in compiled code) the pool is rebuilt and the trials it was
    running are retried; a trial running during three deaths is stored as failed.
``scheduler="tls://HOST:PORT"``
    a Dask distributed cluster; the workers need the same ``encircle`` installed.
    A trial whose worker dies repeatedly (Dask's ``KilledWorker``) is stored as failed.
    :func:`check_scheduler` refuses a malformed address, and ``tcp://`` (no
    authentication, no encryption: whoever reaches a scheduler runs code on its workers)
    to anything but this machine unless ``insecure``; ``tls`` (:class:`TLSFiles`) are the
    client's certificate files (else Dask's configuration, ``distributed.comm.tls``).

``engine`` (``auto``, the default, or ``batch``; :mod:`encircle.experiments.batched`)
first runs every trial the batched engine covers in this process, ``jobs`` threads,
chunk by chunk (:func:`iter_batched`), then the rest with the executor above; with a
scheduler, or ``engine="simulate"``, every trial goes to the executor.
"""

from __future__ import annotations

import contextlib
import errno
import functools
import ipaddress
import os
import re
import socket
import sqlite3
import subprocess
import time
import traceback
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from ..errors import InputError
from ..outputs import check_output
from ..settings import number
from .batched import check_covered, check_engine, run_batched
from .pool import _Pending, worker_pool
from .spec import MAX_JOBS, Experiment
from .store import ResultStore
from .store_checks import damaged, disk_full
from .trials import TrialSpec, check_trials, run_trial

__all__ = [
    "SweepSummary",
    "TLSFiles",
    "check_connect_timeout",
    "check_scheduler",
    "execute",
    "iter_batched",
    "iter_dask",
    "iter_inline",
    "iter_local",
    "provenance",
    "run_sweep",
]

#: A trial running when its pool's workers died this many times is stored as failed.
MAX_WORKER_DEATHS = 3
#: The longest ``connect_timeout`` [s] (``--connect-timeout``): an hour.
MAX_CONNECT_TIMEOUT = 3600.0

Outcome = dict[str, Any]


@functools.cache
def _git_commit() -> str | None:
    """HEAD of the git checkout the package runs from (``+dirty`` if the package's files
    differ from it), or None when it is not a tracked checkout."""
    here = Path(__file__).resolve().parent.parent

    def git(*args: str) -> subprocess.CompletedProcess:
        return subprocess.run(
            ("git", "-C", str(here), *args), capture_output=True, text=True, timeout=10, check=False
        )

    try:
        if git("ls-files", "--error-unmatch", "__init__.py").returncode != 0:
            return None
        head = git("rev-parse", "HEAD")
        if head.returncode != 0:
            return None
        dirty = git("diff", "--quiet", "HEAD", "--", ".").returncode != 0
    except (OSError, subprocess.SubprocessError):
        return None
    return head.stdout.strip() + ("+dirty" if dirty else "")


@functools.cache
def provenance() -> dict[str, Any]:
    """Package version, git commit (or None) and host name of this process."""
    from .. import __version__

    return {"package_version": __version__, "git_commit": _git_commit(), "host": socket.gethostname()}


def execute(spec: TrialSpec) -> Outcome:
    """Run one trial wherever this is called; never raises. Returns ``status`` ("ok" or
    "failed"), ``error`` (one line, or None), the metrics and timings of
    :func:`run_trial`, and this process's provenance with ``finished_at``."""
    t0 = time.perf_counter()
    try:
        out: Outcome = {"status": "ok", "error": None} | run_trial(spec)
    except Exception as e:  # a failing trial is data, not a crash of the sweep
        where = traceback.extract_tb(e.__traceback__)[-1]
        msg = f"{type(e).__name__}: {e}".splitlines()[0]
        out = {
            "status": "failed",
            "error": f"{msg} ({Path(where.filename).name}:{where.lineno})",
            "wall_time_s": time.perf_counter() - t0,
        }
    return out | provenance() | {"finished_at": datetime.now(UTC).isoformat(timespec="milliseconds")}


def _failed(error: str) -> Outcome:
    now = datetime.now(UTC).isoformat(timespec="milliseconds")
    return {"status": "failed", "error": error, "finished_at": now} | provenance()


# --- executors: each yields (spec, outcome) as trials finish -----------------------------


#: Told the trials an executor starts, just before it starts them (the store counts
#: ``claims.attempts`` by it); None: nobody is told.
Begin = Callable[[list[TrialSpec]], None] | None


def iter_inline(specs: Iterable[TrialSpec], begin: Begin = None) -> Iterator[tuple[TrialSpec, Outcome]]:
    """One trial after another in this process."""
    for spec in specs:
        if begin:
            begin([spec])
        yield spec, execute(spec)


def iter_local(specs: Iterable[TrialSpec], jobs: int, begin: Begin = None) -> Iterator[tuple[TrialSpec, Outcome]]:
    """Trials on a pool of ``jobs`` local processes, a few in flight per worker."""
    from concurrent.futures import FIRST_COMPLETED, wait
    from concurrent.futures.process import BrokenProcessPool

    pending = _Pending(specs)
    deaths: dict[str, int] = {}
    window = 2 * jobs
    while pending:
        running: dict[Any, TrialSpec] = {}
        lost: list[TrialSpec] = []  # running when the pool broke
        broken = False
        with worker_pool(jobs) as pool:
            try:  # a pool that cannot start a worker is the set-up's fault, not the trials'
                pool.submit(os.getpid).result()
            except BrokenProcessPool:
                raise InputError(
                    "jobs: the worker processes cannot start (see the traceback above); a script "
                    "that calls run_sweep must guard it with `if __name__ == '__main__':`"
                ) from None
            while (pending or running) and not broken:
                while pending and len(running) < window:
                    if begin:
                        begin([pending.first()])
                    try:
                        running[pool.submit(execute, pending.first())] = pending.first()
                    except BrokenProcessPool:
                        broken = True
                        break
                    pending.popleft()
                done, _ = wait(running, return_when=FIRST_COMPLETED)
                for future in done:
                    spec = running.pop(future)
                    try:
                        outcome = future.result()
                    except BrokenProcessPool:
                        broken = True
                        lost.append(spec)
                        continue
                    yield spec, outcome
            for future, spec in running.items():  # the pool broke: keep what finished
                if future.done() and not future.cancelled() and future.exception() is None:
                    yield spec, future.result()
                else:
                    lost.append(spec)
        for spec in reversed(lost):
            deaths[spec.key] = deaths.get(spec.key, 0) + 1
            if deaths[spec.key] >= MAX_WORKER_DEATHS:
                yield spec, _failed(f"worker process died {MAX_WORKER_DEATHS} times while running this trial")
            else:
                pending.appendleft(spec)


_ADDRESS = re.compile(r"(?:(tcp|tls)://)?(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9._-]+):(\d{1,5})")


@dataclass(frozen=True)
class TLSFiles:
    """The client's side of a TLS Dask cluster: the CA certificate(s), this client's
    certificate and its private key (PEM files; the key may be inside ``cert``)."""

    ca_file: str
    cert: str
    key: str | None = None


def check_scheduler(address: str, insecure: bool = False, tls: TLSFiles | None = None) -> str:
    """``address`` if encircle may connect to it, else an InputError naming it.

    The form is ``tls://HOST:PORT`` or ``tcp://HOST:PORT`` (``HOST:PORT`` is tcp),
    checked before any connection. ``tcp://`` is unauthenticated and unencrypted, so it
    is allowed only to this machine (a loopback address, ``localhost``) unless
    ``insecure``. ``tls://`` needs certificate files: ``tls`` or Dask's configuration.
    """
    m = _ADDRESS.fullmatch(address.strip()) if isinstance(address, str) else None
    port = int(m.group(3)) if m else 0
    if m is None or not 0 < port < 65536:
        raise InputError(
            f"scheduler {address!r}: not a scheduler address; expected tls://HOST:PORT "
            "(or tcp://127.0.0.1:PORT on this machine)"
        )
    scheme, host = m.group(1) or "tcp", m.group(2).strip("[]")
    if scheme == "tcp" and not insecure and not _loopback(host):
        raise InputError(
            f"scheduler {address}: tcp:// to another machine has no authentication or encryption "
            "(whoever reaches the scheduler runs code on its workers); use "
            f"tls://{m.group(2)}:{port} with --tls-ca-file/--tls-cert/--tls-key, an SSH tunnel to "
            f"tcp://127.0.0.1:{port}, or --insecure on a network you trust"
        )
    if scheme == "tls" and tls is None and not _tls_configured():
        raise InputError(
            f"scheduler {address}: tls:// needs --tls-ca-file and --tls-cert (and --tls-key), "
            "or distributed.comm.tls in Dask's configuration"
        )
    return address.strip()


def check_connect_timeout(seconds: Any, where: str = "connect_timeout") -> float:
    """``seconds`` [s] if it is a positive number of at most :data:`MAX_CONNECT_TIMEOUT`,
    else an InputError naming ``where``."""
    return number(seconds, where, positive=True, at_most=MAX_CONNECT_TIMEOUT)


def _loopback(host: str) -> bool:
    if host.lower() == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:  # a host name: not known to be this machine
        return False


def _tls_configured() -> bool:
    try:
        import dask.config
    except ImportError:
        return False
    return bool(dask.config.get("distributed.comm.tls.ca-file", None))


def _drop_quietly(e: BaseException) -> None:
    """Free what exception ``e`` holds (a half-made Dask client, whose ``__del__`` times
    out closing a connection that never opened) without that noise on stderr."""
    import gc
    import sys

    hook = sys.unraisablehook
    sys.unraisablehook = lambda unraisable: None
    try:
        while e is not None:
            e.__traceback__ = None
            e = e.__context__ or e.__cause__  # type: ignore[assignment]
        gc.collect()
    finally:
        sys.unraisablehook = hook


def iter_dask(
    specs: Iterable[TrialSpec],
    scheduler: str,
    connect_timeout: float = 10.0,
    tls: TLSFiles | None = None,
    begin: Begin = None,
) -> Iterator[tuple[TrialSpec, Outcome]]:
    """Trials on the Dask cluster at ``scheduler`` (checked by :func:`check_scheduler`
    first); gives up connecting after ``connect_timeout`` [s]. ``tls``: the client's
    certificate files for a ``tls://`` scheduler."""
    pending = _Pending(specs)
    if not pending:
        return
    try:
        from distributed import Client, Security, as_completed
        from distributed.scheduler import KilledWorker
    except ImportError:
        raise InputError("scheduler: needs dask distributed (the experiments extra): pip install distributed") from None
    kwargs: dict[str, Any] = {}
    if tls is not None:
        kwargs["security"] = Security(
            tls_ca_file=tls.ca_file, tls_client_cert=tls.cert, tls_client_key=tls.key, require_encryption=True
        )
    try:
        client = Client(scheduler, timeout=f"{connect_timeout}s", set_as_default=False, **kwargs)
    except Exception as e:
        error = InputError(f"scheduler {scheduler}: cannot connect ({type(e).__name__}: {str(e)[:200]})")
        _drop_quietly(e)
        raise error from None
    try:
        threads = sum(client.nthreads().values()) or 1
        window = max(32, 4 * threads)
        running: dict[Any, TrialSpec] = {}

        def submit(n: int) -> list:
            out = []
            while pending:
                spec = pending.popleft()
                if begin:
                    begin([spec])
                future = client.submit(execute, spec, pure=False)
                running[future] = spec
                out.append(future)
                if len(out) >= n:
                    break
            return out

        queue = as_completed(submit(window), loop=client.loop)
        for future in queue:
            spec = running.pop(future)
            if future.status == "error":
                exc = future.exception()
                if isinstance(exc, KilledWorker):
                    outcome = _failed(f"KilledWorker: Dask workers died while running this trial ({exc})")
                else:
                    msg = f"{type(exc).__name__}: {exc}".splitlines()[0]
                    raise InputError(f"scheduler {scheduler}: a worker cannot run trials ({msg}); "
                                     "is the same encircle installed on the workers?")
            else:
                outcome = future.result()
            future.release()
            for f in submit(1):
                queue.add(f)
            yield spec, outcome
    finally:
        client.close()


def iter_batched(
    specs: Iterable[TrialSpec], jobs: int, engine: str, begin: Begin = None
) -> Iterator[tuple[TrialSpec, Outcome]]:
    """Covered trials through the batched engine (``jobs`` threads), as each chunk ends;
    then every other trial (and any the batch stopped as non-finite) through
    :func:`iter_inline` or :func:`iter_local`. ``begin`` is told each chunk as it starts."""
    others: list[TrialSpec] = []
    for spec, row in run_batched(specs, engine, threads=jobs, begin=begin):
        if row is None:
            others.append(spec)
            continue
        now = datetime.now(UTC).isoformat(timespec="milliseconds")
        yield spec, {"status": "ok", "error": None} | row | provenance() | {"finished_at": now}
    if jobs == 1 or len(others) <= 1:
        yield from iter_inline(others, begin)
    else:
        yield from iter_local(others, min(jobs, len(others)), begin)


# --- the driver ---------------------------------------------------------------------------


@dataclass(frozen=True)
class SweepSummary:
    """What a sweep did: ``total`` trials in the experiment, ``skipped`` (already stored),
    ``ran`` now, of which ``failed`` failed; ``wall_time_s`` of the whole run;
    ``elsewhere``: trials another sweep on the same database ran (or was running)."""

    total: int
    skipped: int
    ran: int
    failed: int
    wall_time_s: float
    elsewhere: int = 0


def run_sweep(
    experiment: Experiment,
    db: str | Path,
    jobs: int = 1,
    scheduler: str | None = None,
    retry_failed: bool = False,
    on_start: Callable[[int, int], None] | None = None,
    on_result: Callable[[TrialSpec, Outcome], None] | None = None,
    connect_timeout: float = 10.0,
    *,
    insecure: bool = False,
    tls: TLSFiles | None = None,
    engine: str = "auto",
) -> SweepSummary:
    """Run every trial of ``experiment`` not yet stored in ``db`` and store it.

    First every trial passes the checks of a single run
    (:func:`~encircle.experiments.trials.check_trials`), or an InputError names the
    first that does not and nothing is run or written.

    ``retry_failed`` also reruns trials stored as failed. ``on_start(total, todo)`` is
    called once before the first trial and ``on_result(spec, outcome)`` after each
    stored one (the progress bar). ``connect_timeout`` [s] bounds the wait for the
    scheduler; ``insecure`` and ``tls``: :func:`check_scheduler`, done before the
    database is opened. ``engine``: ``auto``, ``batch`` or ``simulate`` (module docstring).
    """
    jobs = number(jobs, "jobs", integer=True, positive=True, at_most=MAX_JOBS)
    check_engine(engine)
    if scheduler is not None and engine == "batch":
        raise InputError("engine batch: the batched engine runs in this process, not with a scheduler")
    if scheduler is not None:
        scheduler = check_scheduler(scheduler, insecure, tls)
    connect_timeout = check_connect_timeout(connect_timeout)
    t0 = time.perf_counter()
    specs = experiment.trials()
    check_trials(specs, experiment.source)  # whole or refused: before the database is made
    if engine == "batch":
        check_covered(specs, experiment.source)
    check_output(db, None, "results database")
    new_db = not Path(db).exists()
    try:
        return _sweep(
            experiment, db, specs, jobs, scheduler, retry_failed, on_start, on_result, connect_timeout, t0, tls, engine
        )
    except BaseException as e:
        if new_db:
            _remove_if_empty(Path(db))
        if (isinstance(e, OSError) and e.errno in (errno.ENOSPC, errno.EDQUOT)) or (
            isinstance(e, sqlite3.Error) and disk_full(e)
        ):
            raise InputError(f"no space left writing {db}; the database is consistent, rerun to resume") from None
        if isinstance(e, sqlite3.Error) and (error := damaged(db, e)) is not None:
            raise error from None
        raise


def _remove_if_empty(db: Path) -> None:
    """Delete the database this sweep created if it stored no trial (a failed start:
    the scheduler unreachable, a bad option), with its ``-wal`` and ``-shm`` files."""
    if not db.is_file():
        return
    try:
        conn = sqlite3.connect(str(db))
        try:
            tables = conn.execute("SELECT COUNT(*) FROM sqlite_master WHERE name = 'trials'").fetchone()[0]
            if tables and conn.execute("SELECT COUNT(*) FROM trials").fetchone()[0]:
                return
        finally:
            conn.close()
    except sqlite3.Error:  # unreadable: removed only when it holds nothing at all
        with contextlib.suppress(OSError):
            if db.stat().st_size:
                return
    for suffix in ("", "-wal", "-shm"):
        with contextlib.suppress(OSError):
            os.unlink(f"{db}{suffix}")


def _sweep(experiment, db, specs, jobs, scheduler, retry_failed, on_start, on_result, connect_timeout, t0, tls, engine):
    with ResultStore(db) as store:
        store.record_experiment(experiment, len(specs), provenance())
        done = store.keys("ok") if retry_failed else store.keys()
        keys = {id(s): s.key for s in specs}
        todo = [s for s in specs if keys[id(s)] not in done]
        if on_start:
            on_start(len(specs), len(todo))
        claimed = elsewhere = 0

        def claim(specs: list[TrialSpec]) -> Iterator[TrialSpec]:
            nonlocal claimed, elsewhere
            for spec in specs:
                if store.claim(keys[id(spec)], retry_failed):
                    claimed += 1
                    yield spec
                else:  # stored, or held by another live sweep, since we looked
                    elsewhere += 1

        def begin(specs: list[TrialSpec]) -> None:
            store.started([keys[id(s)] for s in specs])

        if scheduler:
            results = iter_dask(claim(todo), scheduler, connect_timeout, tls, begin)
        elif engine != "simulate":
            results = iter_batched(claim(todo), jobs, engine, begin)
        elif jobs == 1 or len(todo) <= 1:
            results = iter_inline(claim(todo), begin)
        else:
            results = iter_local(claim(todo), min(jobs, len(todo)), begin)
        failed = 0
        name, digest = experiment.name, experiment.hash
        try:
            for spec, outcome in results:
                store.record(spec, outcome, name, digest, keys[id(spec)])
                failed += outcome["status"] != "ok"
                if on_result:
                    on_result(spec, outcome)
        finally:
            close = getattr(results, "close", None)
            if close:
                close()
            store.release()
    wall = time.perf_counter() - t0
    return SweepSummary(len(specs), len(specs) - len(todo), claimed, failed, wall, elsewhere)
