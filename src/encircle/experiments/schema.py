"""The results database's schema: the columns of the trials table and their SQLite types.

A row holds a trial's identity (:data:`IDENTITY_COLUMNS`, :func:`identity`), its
metrics and timings (:data:`METRIC_COLUMNS`, every field of
:class:`~encircle.metrics.Metrics`) and provenance (:data:`PROVENANCE_COLUMNS`);
:class:`~encircle.experiments.store.ResultStore` creates and fills them.
"""

from __future__ import annotations

import dataclasses
import json
from typing import Any

from ..metrics import Metrics
from .trials import TrialSpec

__all__ = [
    "BOOL_COLUMNS",
    "IDENTITY_COLUMNS",
    "LIST_COLUMNS",
    "METRIC_COLUMNS",
    "PROVENANCE_COLUMNS",
    "SCHEMA_VERSION",
    "TIMING_COLUMNS",
    "identity",
]

SCHEMA_VERSION = 1

def _sql_type(annotation: str) -> str:
    a = str(annotation)
    if a.startswith(("bool", "int")):
        return "INTEGER"
    if a.startswith("float"):
        return "REAL"
    return "TEXT"


#: Metric columns and their SQLite types: every Metrics field, then the trial's timings.
METRIC_COLUMNS: dict[str, str] = {f.name: _sql_type(f.type) for f in dataclasses.fields(Metrics)} | {
    "wall_time_s": "REAL",
    "sim_time_s": "REAL",
}
#: Columns that measure the machine rather than the trial (they differ between runs).
TIMING_COLUMNS = ("planner_ms_per_step", "wall_time_s", "sim_time_s")
IDENTITY_COLUMNS: dict[str, str] = {
    "scenario": "TEXT",
    "scenario_params": "TEXT",
    "pursuers": "TEXT",
    "pursuer_params": "TEXT",
    "evader": "TEXT",
    "evader_params": "TEXT",
    "dynamics": "TEXT",
    "max_time": "REAL",
    "seed": "INTEGER",
}
PROVENANCE_COLUMNS: dict[str, str] = {
    "experiment": "TEXT",
    "experiment_hash": "TEXT",
    "package_version": "TEXT",
    "git_commit": "TEXT",
    "host": "TEXT",
    "finished_at": "TEXT",
}
BOOL_COLUMNS = {f.name for f in dataclasses.fields(Metrics) if str(f.type).startswith("bool")}
#: Metric columns holding a list per trial (each evader's times), stored as JSON text.
LIST_COLUMNS = {f.name for f in dataclasses.fields(Metrics) if str(f.type).startswith("tuple")}


def identity(spec: TrialSpec) -> dict[str, Any]:
    """The identity columns of a trial (parameter mappings as sorted JSON)."""
    d = {k: getattr(spec, k) for k in IDENTITY_COLUMNS}
    for k in ("scenario_params", "pursuer_params", "evader_params"):
        d[k] = json.dumps(dict(d[k]), sort_keys=True, default=str)
    return d

