"""Reading a results database anyone may have written: the file, its schema and every
row are checked before a report or an export uses them, and a damaged or foreign file
is an :class:`~encircle.errors.InputError` naming it.

:func:`check_database` (the file), :func:`_check_schema` (the tables),
:func:`_check_row` (each value's type, the JSON, metrics no trial gives) and
:func:`_check_statuses`; :func:`disk_full` and :func:`damaged` read SQLite's errors.
"""

from __future__ import annotations

import json
import math
import os
import sqlite3
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..errors import InputError
from ..reading import open_regular
from .schema import IDENTITY_COLUMNS, LIST_COLUMNS, METRIC_COLUMNS, PROVENANCE_COLUMNS

if TYPE_CHECKING:
    from .store import ResultStore

__all__ = ["MAX_DATABASE_BYTES", "STATUSES", "check_database", "damaged", "disk_full"]


#: The largest results database opened [bytes]: 64 GiB, a bound on what a damaged size field can claim.
MAX_DATABASE_BYTES = 64 * 2**30
_SQLITE_MAGIC = b"SQLite format 3\x00"


def check_database(path: Path) -> bool:
    """Whether ``path`` holds a database (False: an empty file, which SQLite treats as a
    new one). It must be a regular file of at most :data:`MAX_DATABASE_BYTES`
    (:func:`encircle.reading.check_regular`) that starts with SQLite's header and is a
    whole number of its pages; an InputError naming it otherwise."""
    with open_regular(path, what="results database", max_bytes=MAX_DATABASE_BYTES) as f:
        size = os.fstat(f.fileno()).st_size
        header = f.read(100)
    if size == 0:
        return False
    if len(header) < 100 or not header.startswith(_SQLITE_MAGIC):
        raise InputError(f"{path}: not a results database (not an SQLite file)")
    page = int.from_bytes(header[16:18], "big")
    page = 65536 if page == 1 else page
    if page < 512 or page & (page - 1) or size % page:
        raise InputError(f"{path}: damaged results database (its size, {size:,} bytes, is not a whole number of "
                         f"{page:,}-byte pages)")
    return True


def disk_full(e: sqlite3.Error) -> bool:
    """Whether SQLite's error ``e`` says the disk (or the quota) is full."""
    return getattr(e, "sqlite_errorcode", None) == sqlite3.SQLITE_FULL or "disk is full" in str(e)


def damaged(path: str | Path, e: sqlite3.Error) -> InputError | None:
    """The one-line error for SQLite's "database disk image is malformed" or "file is
    not a database" met while using ``path``; None for any other error."""
    if getattr(e, "sqlite_errorcode", None) in (sqlite3.SQLITE_CORRUPT, sqlite3.SQLITE_NOTADB):
        return InputError(f"{path}: damaged results database ({e})")
    return None


def _readonly_uri(path: Path) -> str:
    """The ``file:`` URI opening ``path`` read-only: SQLite then never checkpoints,
    deletes or rewrites anything. A WAL database without its ``-wal`` file holds all
    its data in the main file and is opened ``immutable`` as well, so that reading it
    creates no ``-wal`` or ``-shm`` file either."""
    from urllib.request import pathname2url

    uri = "file:" + pathname2url(str(path.resolve())) + "?mode=ro"
    with open(path, "rb") as f:
        header = f.read(100)
    wal = len(header) == 100 and header[18] == 2  # the file format's "WAL" read version
    if wal and not Path(f"{path}-wal").exists():
        uri += "&immutable=1"
    return uri


#: Columns :func:`encircle.experiments.report.write_report` and the export read.
_REQUIRED = ("key", "status", *IDENTITY_COLUMNS, "captured", "escaped", "timed_out", "collisions", "capture_time",
             "min_obstacle_distance", "min_pursuer_distance")
_EXPERIMENT_COLUMNS = ("hash", "name", "source", "description", "trials", "package_version", "git_commit",
                       "first_run_at")


def _check_schema(conn: sqlite3.Connection, path: Path, complete: bool = True) -> None:
    """An InputError unless ``conn`` holds this package's results tables; ``complete``
    False (a sweep, which adds the columns and tables an older version lacked) asks only
    for a trials table keyed as every version wrote it."""
    have = {r[1] for r in conn.execute("PRAGMA table_info(trials)")}
    if not have:
        raise InputError(f"{path}: not a results database (no trials table)")
    missing = [c for c in (_REQUIRED if complete else _REQUIRED[:2]) if c not in have]
    if missing:
        raise InputError(f"{path}: not a results database (the trials table has no column {', '.join(missing)})")
    if not complete:
        return
    have = {r[1] for r in conn.execute("PRAGMA table_info(experiments)")}
    missing = [c for c in _EXPERIMENT_COLUMNS if c not in have]
    if missing:
        what = "no experiments table" if not have else f"the experiments table has no column {', '.join(missing)}"
        raise InputError(f"{path}: not a results database ({what})")


_PYTHON_TYPES: dict[str, tuple[type, ...]] = {"INTEGER": (int,), "REAL": (int, float), "TEXT": (str,)}
#: The type each column of this package's schema has, whatever a file declares.
_OWN_TYPES = {"key": "TEXT", "status": "TEXT", "error": "TEXT"} | IDENTITY_COLUMNS | METRIC_COLUMNS | PROVENANCE_COLUMNS


#: The statuses a trial is stored with.
STATUSES = ("ok", "failed")
#: Metrics that are distances or lengths [m]: never negative, never NaN (the minima are
#: also finite: a trial with no obstacle or one pursuer stores NULL).
_DISTANCES = ("min_obstacle_distance", "min_pursuer_distance", "evader_min_obstacle_distance")
_LENGTHS = ("final_capture_distance", "mean_path_length", "evader_path_length")
#: Metrics that count: integers, never negative.
_COUNTS = ("steps", "collisions", "obstacle_collisions", "pursuer_collisions", "encirclement_losses", "fallbacks",
           "evaders", "evaders_captured", "evaders_escaped", "evader_collisions")
_TIMES = ("capture_time", "encirclement_time")
_OUTCOMES = ("captured", "escaped", "timeout")


def _impossible(r: dict[str, Any]) -> str | None:
    """What is impossible in the metrics of stored ``ok`` trial ``r`` (a value no trial
    gives: a negative or non-finite minimum distance, a negative count, an outcome that
    is not one, a capture without a capture time), or None."""
    for k in _DISTANCES:
        v = r.get(k)
        if v is not None and not (math.isfinite(v) and v >= 0):
            return f"{k} is {v!r} (a distance: finite and >= 0, or null)"
    for k in _LENGTHS:
        v = r.get(k)
        if v is not None and not v >= 0:  # NaN fails too
            return f"{k} is {v!r} (a length: >= 0)"
    for k in _COUNTS:
        v = r.get(k)
        if v is not None and (isinstance(v, float) or v < 0):
            return f"{k} is {v!r} (a count: an integer >= 0)"
    for k in _TIMES:
        v = r.get(k)
        if v is not None and not (math.isfinite(v) and v >= 0):
            return f"{k} is {v!r} (a time: finite and >= 0, or null)"
    if "outcome" in r and r["outcome"] not in _OUTCOMES:
        return f"outcome is {r['outcome']!r} (one of {', '.join(_OUTCOMES)})"
    if r.get("captured") and r.get("capture_time") is None:
        return "captured without a capture_time"
    return None


def _check_row(r: dict[str, Any], types: dict[str, str], path: Path, complete: bool) -> None:
    """Decode the parameter and list JSON of row ``r`` (in place) and check every value has its
    column's type (SQLite stores any value in any column), and if ``complete`` that the
    key, status, names and seed are there, the status is known and an ``ok`` trial's
    metrics are possible (:func:`_impossible`); an InputError otherwise."""
    for k, v in r.items():
        want = _OWN_TYPES.get(k) or types.get(k, "")
        allowed = _PYTHON_TYPES.get(want, ())
        if v is not None and allowed and not isinstance(v, allowed):
            raise InputError(f"{path}: trial {str(r.get('key'))[:40]!r}: column {k!r} holds {type(v).__name__} "
                             f"{str(v)[:40]!r}, expected {want}")
    if not isinstance(r.get("key"), str) or not isinstance(r.get("status"), str):
        raise InputError(f"{path}: a trial without a key or status")
    for k in ("scenario", "pursuers", "evader", "seed") if complete else ():
        if r.get(k) is None:
            raise InputError(f"{path}: trial {r['key'][:40]!r}: no {k}")
    if complete and r["status"] not in STATUSES:
        raise InputError(f"{path}: trial {r['key'][:40]!r}: unknown status {r['status'][:40]!r} (ok or failed)")
    why = _impossible(r) if complete and r["status"] == "ok" else None
    if why is not None:
        raise InputError(f"{path}: trial {r['key'][:40]!r}: impossible metrics: {why}")
    for k in ("scenario_params", "pursuer_params", "evader_params"):
        try:
            value = json.loads(r[k]) if r.get(k) else {}
        except (ValueError, RecursionError):
            raise InputError(f"{path}: trial {r['key'][:40]!r}: column {k!r} is not JSON") from None
        if not isinstance(value, dict):
            raise InputError(f"{path}: trial {r['key'][:40]!r}: column {k!r} is not a JSON object")
        r[k] = value
    for k in LIST_COLUMNS:  # several evaders' times: JSON lists of numbers or null
        if r.get(k) is None:
            continue
        try:
            value = json.loads(r[k])
        except (TypeError, ValueError, RecursionError):
            raise InputError(f"{path}: trial {r['key'][:40]!r}: column {k!r} is not JSON") from None
        if not isinstance(value, list) or not all(v is None or isinstance(v, (int, float)) for v in value):
            raise InputError(f"{path}: trial {r['key'][:40]!r}: column {k!r} is not a JSON list of numbers")
        r[k] = value


def _check_statuses(store: ResultStore) -> None:
    """InputError naming the first trial whose status is neither ok nor failed (such a
    row would vanish from every count of a report: it is refused instead)."""
    marks = ", ".join("?" for _ in STATUSES)
    found = store.conn.execute(
        f"SELECT key, status, COUNT(*) OVER () FROM trials WHERE status IS NULL OR status NOT IN ({marks}) "
        "ORDER BY key LIMIT 1",
        STATUSES,
    ).fetchone()
    if found is not None:
        key, status, count = found
        raise InputError(f"{store.path}: {count} trials with a status neither ok nor failed; trial "
                         f"{str(key)[:40]!r} has {str(status)[:40]!r}")


