"""Export a results database to Parquet for pandas, DuckDB or polars.

``trials.parquet`` has every column of the ``trials`` table, the parameter mappings as
JSON text and also flattened into one column each, named ``scenario_<name>``,
``pursuers_<name>`` and ``evader_<name>`` (null where a trial does not set it);
``experiments.parquet`` has the ``experiments`` table. :func:`load_frame` gives the same
trials as a pandas DataFrame, without a file (pandas is optional: ``pip install pandas``).
"""

from __future__ import annotations

import json
import sqlite3
from pathlib import Path
from typing import Any

from ..errors import InputError
from ..outputs import atomic_write, check_output_dir, staged_output_dir
from .schema import BOOL_COLUMNS
from .store import reading

__all__ = ["export_parquet", "flat_param_columns", "load_frame"]

_PREFIX = {"scenario_params": "scenario_", "pursuer_params": "pursuers_", "evader_params": "evader_"}


def load_frame(db: str | Path, status: str | None = "ok"):
    """The trials of a results database as a pandas DataFrame, one row per trial.

    The columns of ``trials.parquet`` (see the module docstring): every stored column,
    booleans as bool, the parameter mappings as dicts, and one flattened column per
    parameter. ``status``: ``"ok"`` (default), another status, or None for every trial.
    Raises :class:`encircle.errors.InputError` when pandas is not installed or ``db`` is
    not there.
    """
    try:
        import pandas as pd
    except ImportError:
        raise InputError("load_frame needs pandas (the experiments extra): pip install pandas") from None
    if not Path(db).is_file():
        raise InputError(f"{db}: no such results database")
    with reading(db) as store:
        rows = store.rows(status)
    frame = pd.DataFrame(rows)
    for name, values in flat_param_columns(rows).items():
        frame[name] = values
    return frame


def flat_param_columns(rows: list[dict[str, Any]]) -> dict[str, list[Any]]:
    """One column per parameter seen in ``rows`` (whose parameter fields are dicts)."""
    cols: dict[str, list[Any]] = {}
    for field, prefix in _PREFIX.items():
        names = sorted({k for r in rows for k in r[field]})
        for k in names:
            cols[prefix + k] = [r[field].get(k) for r in rows]
    return cols


def _array(values: list[Any], sql_type: str | None = None):
    import pyarrow as pa

    arrow_type = {"TEXT": pa.string(), "REAL": pa.float64(), "INTEGER": pa.int64(), "BOOL": pa.bool_()}.get(sql_type)
    try:
        return pa.array(values, type=arrow_type)
    except (pa.ArrowInvalid, pa.ArrowTypeError):  # mixed types: keep them as text
        return pa.array([None if v is None else json.dumps(v) if not isinstance(v, str) else v for v in values])


def _cell(name: str, value: Any) -> Any:
    return json.dumps(value, sort_keys=True) if name in _PREFIX else value


def _table(cur: sqlite3.Cursor):
    import pyarrow as pa

    names = [c[0] for c in cur.description]
    data = cur.fetchall()
    return pa.table({n: _array([r[i] for r in data]) for i, n in enumerate(names)})


def export_parquet(db: str | Path, out_dir: str | Path) -> list[Path]:
    """Write ``trials.parquet`` and ``experiments.parquet`` into ``out_dir``; returns the paths."""
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        raise InputError("Parquet export: needs pyarrow (the experiments extra): pip install pyarrow") from None
    out = check_output_dir(out_dir, "Parquet files")
    with reading(db) as store:  # read and checked before anything is written
        rows = store.rows(status=None)
        cols = {n: [_cell(n, r[n]) for r in rows] for n in store.columns}
        types = {n: "BOOL" if n in BOOL_COLUMNS else t for n, t in store.column_types.items()}
        cols = {k: _array(v, types.get(k)) for k, v in cols.items()}
        trials = pa.table(cols | {k: _array(v) for k, v in flat_param_columns(rows).items()})
        experiments = _table(store.conn.execute("SELECT * FROM experiments ORDER BY first_run_at"))
    names = ["trials.parquet", "experiments.parquet"]
    with staged_output_dir(out) as stage:  # both files or neither
        for table, name in zip((trials, experiments), names):
            with atomic_write(stage / name) as tmp:
                pq.write_table(table, tmp)
    return [out / name for name in names]
