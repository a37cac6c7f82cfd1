"""The results store: one SQLite row per trial, keyed by :attr:`TrialSpec.key`.

Only the sweep's driver writes; it commits each finished trial on its own (WAL mode), so
a crash at any moment loses at most the trials still running, never a committed one,
and a re-run skips every key already present. A row holds the trial's identity (scenario,
strategies, parameters as JSON, dynamics, max_time, seed), ``status`` (``ok`` or
``failed``, with ``error``), every field of :class:`~encircle.metrics.Metrics`, the
trial's ``wall_time_s`` and ``sim_time_s``, and provenance: ``package_version``,
``git_commit`` (when the package runs from a git checkout), ``experiment`` and
``experiment_hash``, ``host`` and ``finished_at`` (UTC, ISO 8601). The metrics of games of
several evaders are columns too (NULL for one evader); each evader's times are JSON lists.

Claims: several sweeps may share one database, and none runs a trial another is
running. Before a trial starts its sweep takes the trial's row in the ``claims`` table
(:meth:`ResultStore.claim`, one ``BEGIN IMMEDIATE`` transaction: the trial is not
stored, and no live sweep holds it). A claim names its owner: the sweep's id, host,
process id and that process's start time, and a heartbeat the owner renews with every
claim and every stored trial. A claim is stale, and taken over, when its owner is gone:
on the same host, its process no longer runs (or the pid now belongs to a newer
process); from another host, its heartbeat is older than :data:`CLAIM_LEASE_S`. So a
``kill -9``'d sweep's trials are run by the next sweep, and ``attempts`` counts how
many times a sweep started each trial: handed it to an executor (the batched engine
starting its chunk, a worker pool or a cluster taking it, or this process running it),
not merely claimed it (:meth:`ResultStore.started`). Storing a trial ends its claim (the row stays, without an
owner); a sweep that ends (or fails) releases the rest.

The columns are defined in :mod:`.schema`; the checks that a database anyone may have
written passes before it is read are in :mod:`.store_checks`.
"""


from __future__ import annotations

import json
import os
import socket
import sqlite3
import time
import uuid
from collections.abc import Iterator
from contextlib import contextmanager
from datetime import UTC
from pathlib import Path
from typing import Any

from ..errors import InputError
from .schema import (
    BOOL_COLUMNS,
    IDENTITY_COLUMNS,
    LIST_COLUMNS,
    METRIC_COLUMNS,
    PROVENANCE_COLUMNS,
    SCHEMA_VERSION,
    TIMING_COLUMNS,
    identity,
)
from .store_checks import _check_row, _check_schema, _check_statuses, _readonly_uri, check_database, disk_full
from .trials import TrialSpec

__all__ = [
    "BOOL_COLUMNS",
    "CLAIM_LEASE_S",
    "IDENTITY_COLUMNS",
    "LIST_COLUMNS",
    "METRIC_COLUMNS",
    "PROVENANCE_COLUMNS",
    "TIMING_COLUMNS",
    "ResultStore",
    "reading",
]

#: A claim from another host whose heartbeat is older than this [s] is stale (its sweep
#: is taken to be dead); on the same host the owner's process is checked instead.
CLAIM_LEASE_S = 600.0


def _process_start(pid: int) -> str | None:
    """When process ``pid`` started (clock ticks since boot, from /proc), or None where
    that is not known: with the pid it tells a process from a later one given the same pid."""
    try:
        with open(f"/proc/{pid}/stat", encoding="ascii", errors="replace") as f:
            return f.read().rsplit(")", 1)[1].split()[19]
    except (OSError, IndexError):
        return None


def _process_alive(pid: int, started: str | None) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # someone else's process: it exists
        pass
    return started is None or _process_start(pid) in (started, None)




class ResultStore:
    """An open results database. ``ResultStore(path)`` creates it if needed (and adds
    columns for metrics that a newer package defines); ``readonly`` opens an existing
    one without touching its schema. Use as a context manager."""

    def __init__(self, path: str | Path, readonly: bool = False):
        self.path = Path(path)
        self.readonly = readonly
        if readonly and not self.path.exists():
            raise InputError(f"{self.path}: no such database")
        existing = check_database(self.path) if readonly or self.path.exists() else False
        try:
            if readonly:
                self.conn = sqlite3.connect(_readonly_uri(self.path), uri=True, timeout=30.0, isolation_level=None)
            else:
                self.conn = sqlite3.connect(str(self.path), timeout=30.0, isolation_level=None)
            self.conn.execute("PRAGMA busy_timeout = 30000")
            if existing and (readonly or self.conn.execute("SELECT COUNT(*) FROM sqlite_master").fetchone()[0]):
                _check_schema(self.conn, self.path, complete=readonly)  # nothing added to another program's file
            if not readonly:
                self.conn.execute("PRAGMA journal_mode = WAL")
                self.conn.execute("PRAGMA synchronous = NORMAL")
                self._create()
            info = self.conn.execute("PRAGMA table_info(trials)").fetchall()
        except InputError:
            self.conn.close()
            raise
        except (sqlite3.DatabaseError, UnicodeDecodeError) as e:
            if hasattr(self, "conn"):
                self.conn.close()
            if isinstance(e, sqlite3.Error) and disk_full(e):
                raise InputError(f"no space left writing {self.path}; free some space and rerun") from None
            raise InputError(f"{self.path}: not a results database ({e})") from None
        #: Column names of the trials table, in order, and their declared SQLite types.
        self.column_types: dict[str, str] = {r[1]: (r[2].split() or ["TEXT"])[0] for r in info}
        self.columns = list(self.column_types)
        if not self.columns:
            raise InputError(f"{self.path}: not a results database (no trials table)")

    def _create(self) -> None:
        cols = {"key": "TEXT PRIMARY KEY", "status": "TEXT NOT NULL", "error": "TEXT"}
        cols |= IDENTITY_COLUMNS | METRIC_COLUMNS | PROVENANCE_COLUMNS
        body = ", ".join(f'"{k}" {t}' for k, t in cols.items())
        with self.conn:
            # IMMEDIATE: take the write lock first (waiting busy_timeout for it); a deferred
            # transaction that reads the schema and then writes fails at once with "database
            # is locked" when another sweep creates the same database at the same moment.
            self.conn.execute("BEGIN IMMEDIATE")
            self.conn.execute(f"CREATE TABLE IF NOT EXISTS trials ({body})")
            self.conn.execute(
                "CREATE TABLE IF NOT EXISTS experiments (hash TEXT PRIMARY KEY, name TEXT, source TEXT, "
                "description TEXT, trials INTEGER, package_version TEXT, git_commit TEXT, first_run_at TEXT)"
            )
            self.conn.execute("CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT)")
            self.conn.execute(
                "CREATE TABLE IF NOT EXISTS claims (key TEXT PRIMARY KEY, owner TEXT, host TEXT, pid INTEGER, "
                "process_start TEXT, heartbeat REAL, attempts INTEGER NOT NULL DEFAULT 0)"
            )
            self.conn.execute("INSERT OR IGNORE INTO meta VALUES ('schema_version', ?)", (str(SCHEMA_VERSION),))
            have = {r[1] for r in self.conn.execute("PRAGMA table_info(trials)")}
            for k, t in cols.items():
                if k not in have:
                    self.conn.execute(f'ALTER TABLE trials ADD COLUMN "{k}" {t}')

    def __enter__(self) -> ResultStore:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        self.conn.close()

    # -- claims (module docstring) ---------------------------------------------------------
    @property
    def owner(self) -> str:
        """This store's claim owner id (one per open store: one sweep)."""
        if not hasattr(self, "_owner"):
            self._host, self._pid = socket.gethostname(), os.getpid()
            self._owner = f"{self._host}:{self._pid}:{uuid.uuid4().hex[:12]}"
        return self._owner

    def _claim_is_live(self, owner: str | None, host: str, pid: int, started: str | None, heartbeat: float) -> bool:
        if owner is None or owner == self.owner:
            return False
        if host == self._host:
            return _process_alive(pid, started)
        return time.time() - heartbeat < CLAIM_LEASE_S

    def claim(self, key: str, retry_failed: bool = False) -> bool:
        """Take trial ``key`` for this sweep: True unless it is stored (``ok``, or
        ``failed`` too without ``retry_failed``) or a live sweep holds it. Renews this
        sweep's other claims."""
        owner, now = self.owner, time.time()
        with self.conn:
            self.conn.execute("BEGIN IMMEDIATE")
            stored = self.conn.execute("SELECT status FROM trials WHERE key = ?", (key,)).fetchone()
            if stored is not None and (stored[0] == "ok" or not retry_failed):
                return False
            held = self.conn.execute(
                "SELECT owner, host, pid, process_start, heartbeat FROM claims WHERE key = ?", (key,)
            ).fetchone()
            if held is not None and self._claim_is_live(*held):
                return False
            self.conn.execute(
                "INSERT INTO claims VALUES (?, ?, ?, ?, ?, ?, 0) ON CONFLICT(key) DO UPDATE SET "
                "owner = excluded.owner, host = excluded.host, pid = excluded.pid, "
                "process_start = excluded.process_start, heartbeat = excluded.heartbeat",
                (key, owner, self._host, self._pid, _process_start(self._pid), now),
            )
            self.conn.execute("UPDATE claims SET heartbeat = ? WHERE owner = ?", (now, owner))
        return True

    def started(self, keys: list[str]) -> None:
        """Count an attempt of each of this sweep's claimed trials ``keys``: an executor
        starts them now (a claim alone is not an attempt: a sweep killed before it starts
        a claimed trial did not attempt it)."""
        if not keys:
            return
        with self.conn:
            self.conn.execute("BEGIN IMMEDIATE")
            self.conn.executemany(
                "UPDATE claims SET attempts = attempts + 1 WHERE key = ? AND owner = ?", [(k, self.owner) for k in keys]
            )

    def release(self) -> None:
        """Give up this sweep's claims (a claim row stays, ownerless, with its ``attempts``)."""
        if hasattr(self, "_owner"):
            with self.conn:
                self.conn.execute("BEGIN IMMEDIATE")
                self.conn.execute("UPDATE claims SET owner = NULL WHERE owner = ?", (self._owner,))

    def attempts(self) -> dict[str, int]:
        """How many times a sweep started each claimed trial (:meth:`started`), by key."""
        try:
            return dict(self.conn.execute("SELECT key, attempts FROM claims").fetchall())
        except sqlite3.OperationalError:  # a database from before claims
            return {}

    def keys(self, status: str | None = None) -> set[str]:
        """Keys of the stored trials (all, or those with ``status``)."""
        if status is None:
            return {r[0] for r in self.conn.execute("SELECT key FROM trials")}
        return {r[0] for r in self.conn.execute("SELECT key FROM trials WHERE status = ?", (status,))}

    def record_experiment(self, experiment, n_trials: int, provenance: dict[str, Any]) -> None:
        from datetime import datetime

        with self.conn:
            self.conn.execute("BEGIN")
            self.conn.execute(
                "INSERT OR IGNORE INTO experiments VALUES (?, ?, ?, ?, ?, ?, ?, ?)",
                (
                    experiment.hash,
                    experiment.name,
                    experiment.source,
                    experiment.description,
                    n_trials,
                    provenance.get("package_version"),
                    provenance.get("git_commit"),
                    datetime.now(UTC).isoformat(timespec="seconds"),
                ),
            )

    def record(
        self,
        spec: TrialSpec,
        outcome: dict[str, Any],
        experiment: str | None,
        experiment_hash: str | None,
        key: str | None = None,
    ) -> None:
        """Store one finished trial and commit. A stored ``ok`` row is never replaced; a
        stored ``failed`` row is replaced by the new outcome (a retry). ``key`` saves
        recomputing ``spec.key``."""
        row = {"key": key or spec.key} | identity(spec) | {"experiment": experiment, "experiment_hash": experiment_hash}
        for k, v in outcome.items():
            if k in self.columns and k not in row:
                # Per-evader lists (several evaders) are stored as JSON text.
                row[k] = (
                    int(v)
                    if k in BOOL_COLUMNS and v is not None
                    else json.dumps(v)
                    if isinstance(v, (list, tuple))
                    else v
                )
        names = ", ".join(f'"{k}"' for k in row)
        marks = ", ".join("?" for _ in row)
        update = ", ".join(f'"{k}" = excluded."{k}"' for k in row if k != "key")
        with self.conn:
            self.conn.execute("BEGIN IMMEDIATE")
            self.conn.execute(
                f"INSERT INTO trials ({names}) VALUES ({marks}) "
                f"ON CONFLICT(key) DO UPDATE SET {update} WHERE trials.status = 'failed'",
                tuple(row.values()),
            )
            if hasattr(self, "_owner"):  # a claiming sweep: this claim is done, the others renewed
                self.conn.execute("UPDATE claims SET owner = NULL WHERE key = ?", (row["key"],))
                self.conn.execute("UPDATE claims SET heartbeat = ? WHERE owner = ?", (time.time(), self._owner))

    def rows(self, status: str | None = "ok") -> list[dict[str, Any]]:
        """Stored trials as dicts (booleans as bool, parameter JSON decoded), by key."""
        cur = self.conn.execute(
            "SELECT * FROM trials" + (" WHERE status = ?" if status else "") + " ORDER BY key",
            (status,) if status else (),
        )
        names = [c[0] for c in cur.description]
        out = []
        for values in cur:
            r = dict(zip(names, values))
            _check_row(r, self.column_types, self.path, complete=self.readonly)
            for k in BOOL_COLUMNS:
                if r.get(k) is not None:
                    r[k] = bool(r[k])
            out.append(r)
        return out

    def experiments(self) -> list[dict[str, Any]]:
        cur = self.conn.execute("SELECT * FROM experiments ORDER BY first_run_at")
        names = [c[0] for c in cur.description]
        return [dict(zip(names, v)) for v in cur]

    def counts(self) -> dict[str, int]:
        return dict(self.conn.execute("SELECT status, COUNT(*) FROM trials GROUP BY status").fetchall())


@contextmanager
def reading(db: str | Path) -> Iterator[ResultStore]:
    """The results database ``db`` opened read-only, for reports and exports: a
    damaged file, found while opening or while reading it, is an InputError naming it."""
    with ResultStore(db, readonly=True) as store:
        try:
            _check_statuses(store)
            yield store
        except (sqlite3.DatabaseError, UnicodeDecodeError) as e:  # text that is not UTF-8 too
            raise InputError(f"{db}: damaged results database ({e})") from None
