"""A recorded trial: positions over time, saved to and loaded from ``.npz``.

Saving is atomic (:mod:`encircle.outputs`): the file appears whole or not at all, and
only under a name ending in ``.npz`` (numpy would append one to any other name).
Loading trusts nothing in the file: before anything is decompressed, the zip directory
must list at most :data:`MAX_NPZ_MEMBERS` ``.npy`` members whose sizes add up to at most
:data:`MAX_NPZ_BYTES`, and each member's array header must declare no more data than
the member holds; then every array must have the shape, kind and finiteness a
trajectory has, positions within :data:`MAX_WORLD_SIZES` world sizes of the world.
Anything else is one :class:`~encircle.errors.InputError` naming the
file and the problem.
"""

from __future__ import annotations

import json
import math
import struct
import zipfile
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError
from ..outputs import atomic_write, check_output
from ..reading import open_zip
from ..world.loader import parse_mapping
from ..world.parsing import scenario_from_dict
from ..world.scenario import Scenario

__all__ = [
    "DERIVATIVE_FIELDS",
    "MAX_NPZ_BYTES",
    "MAX_NPZ_MEMBERS",
    "MAX_WORLD_SIZES",
    "SEVERAL_FIELDS",
    "Trajectory",
    "load_trajectory",
    "read_npz",
    "trajectory_from_arrays",
]

#: The most bytes the arrays of a trajectory file may take once decompressed, as its
#: zip directory declares them (2 GiB: a run of MAX_STEPS samples of 32 pursuers with
#: velocities and accelerations is about 1.6 GB).
MAX_NPZ_BYTES = 2 * 1024**3
#: The most arrays a trajectory file may hold.
MAX_NPZ_MEMBERS = 1000
#: How far outside the scenario's world (in world sizes) a recorded position may lie.
MAX_WORLD_SIZES = 1000

#: Optional per-sample arrays of models with more state than positions.
DERIVATIVE_FIELDS = (
    "pursuer_velocities",
    "evader_velocities",
    "pursuer_accelerations",
    "evader_accelerations",
    "pursuer_headings",
    "evader_headings",
)

#: Per-sample arrays of a game of several evaders (None with one evader).
SEVERAL_FIELDS = ("evaders", "evader_status", "assignment", "group_phase", "group_box")
#: The integer arrays and the type each is recorded in.
_INTEGER_FIELDS: dict[str, type[np.integer]] = {
    "phase": np.int8,
    "evader_status": np.int8,
    "assignment": np.int16,
    "group_phase": np.int8,
}


@dataclass(frozen=True, eq=False)
class Trajectory:
    """States at t = 0, Δt, ..., T·Δt (T + 1 samples).

    t : (T+1,) [s]; pursuers : (T+1, n, 2) [m]; evader : (T+1, 2) [m];
    encirclement_distance : (T+1,) d_e [m]; phase : (T+1,) int8, the pursuers'
    strategy phase at each sample (0 encircling, 1 capturing, -1 none) — the phase
    the step *from* that sample was planned in; box : (T+1, 4) E as
    [x_lo, y_lo, x_hi, y_hi] (NaN when the strategy has none), planned at that sample;
    cells : the last plan's cells (n + 1 arrays (k, 2), pursuers then evader), for figures.

    Models with more state than positions also record, per sample (None otherwise):
    pursuer_velocities (T+1, n, 2) / evader_velocities (T+1, 2) [m/s];
    pursuer_accelerations / evader_accelerations [m/s²] (triple integrator);
    pursuer_headings (T+1, n) / evader_headings (T+1,) [rad] (unicycle). A sample's
    velocity is the model's at the end of the step into it (0 at t = 0).

    A game of several (m) evaders also records (None otherwise): evaders (T+1, m, 2) [m]
    (``evader`` is then evader 0's); evader_status (T+1, m) int8, 0 in the game,
    1 captured, 2 escaped; assignment (T+1, n) int16, the evader each pursuer's plan
    at that sample was for (−1: none recorded); group_phase (T+1, m) int8 and
    group_box (T+1, m, 4), the phase and E of each evader's group. ``cells`` then
    holds n + m arrays.
    """

    scenario: Scenario
    t: np.ndarray
    pursuers: np.ndarray
    evader: np.ndarray
    encirclement_distance: np.ndarray
    phase: np.ndarray
    box: np.ndarray
    cells: tuple[np.ndarray, ...] = field(default=())
    meta: dict = field(default_factory=dict)
    pursuer_velocities: np.ndarray | None = None
    evader_velocities: np.ndarray | None = None
    pursuer_accelerations: np.ndarray | None = None
    evader_accelerations: np.ndarray | None = None
    pursuer_headings: np.ndarray | None = None
    evader_headings: np.ndarray | None = None
    evaders: np.ndarray | None = None
    evader_status: np.ndarray | None = None
    assignment: np.ndarray | None = None
    group_phase: np.ndarray | None = None
    group_box: np.ndarray | None = None

    @property
    def evader_positions(self) -> np.ndarray:
        """(T+1, m, 2) every evader's positions [m] (m = 1: ``evader`` as one column)."""
        return self.evaders if self.evaders is not None else self.evader[:, None, :]

    @property
    def steps(self) -> int:
        return int(self.t.shape[0] - 1)

    def save(self, path: str | Path) -> None:
        """Write ``.npz`` with arrays t, pursuers, evader, encirclement_distance, phase, box,
        the final cells, and the scenario (and run metadata) as JSON text; atomically,
        and only to a name ending in ``.npz`` (an InputError otherwise)."""
        arrays: dict[str, np.ndarray] = {
            "t": self.t,
            "pursuers": self.pursuers,
            "evader": self.evader,
            "encirclement_distance": self.encirclement_distance,
            "phase": self.phase,
            "box": self.box,
            "scenario": np.array(json.dumps(self.scenario.to_dict())),
            "meta": np.array(json.dumps(self.meta)),
        }
        arrays |= {f"cell_{i}": c for i, c in enumerate(self.cells)}
        arrays |= {k: v for k in DERIVATIVE_FIELDS + SEVERAL_FIELDS if (v := getattr(self, k)) is not None}
        with atomic_write(check_output(path, (".npz",), "trajectory")) as tmp:
            np.savez_compressed(tmp, **arrays)  # type: ignore[arg-type]  # the stub types a keyword allow_pickle


#: zipfile, zlib and numpy's ways of saying a file is damaged.
_DAMAGED = (zipfile.BadZipFile, zlib.error, ValueError, EOFError, OSError, NotImplementedError, struct.error,
            UnicodeDecodeError, SyntaxError)


def read_npz(path: str | Path) -> dict[str, np.ndarray]:
    """The arrays of ``.npz`` file ``path`` by name, checked as the module docstring says
    before any is decompressed (no pickled objects); an InputError naming the file and
    the problem otherwise."""
    zf = open_zip(
        path, what="trajectory file", max_bytes=MAX_NPZ_BYTES, max_members=MAX_NPZ_MEMBERS, max_inflated=MAX_NPZ_BYTES
    )
    with zf:
        infos = zf.infolist()
        if not infos:
            raise InputError(f"{path}: not a trajectory file (an empty archive)")
        data: dict[str, np.ndarray] = {}
        for info in infos:
            name = info.filename
            if not name.endswith(".npy") or name[:-4] in data:
                raise InputError(f"{path}: not a trajectory file (unexpected member {name!r})")
            try:
                with zf.open(info) as f:
                    major, _ = np.lib.format.read_magic(f)
                    header = np.lib.format.read_array_header_1_0 if major == 1 else np.lib.format.read_array_header_2_0
                    shape, _, dtype = header(f)
                    if dtype.hasobject:
                        raise InputError(f"{path}: array {name[:-4]!r} holds Python objects, which are not read")
                    if math.prod(shape) * dtype.itemsize > info.file_size:
                        raise InputError(
                            f"{path}: array {name[:-4]!r} declares shape {shape} of {dtype}, more data than it holds"
                        )
                with zf.open(info) as f:
                    data[name[:-4]] = np.lib.format.read_array(f, allow_pickle=False)
            except InputError:
                raise
            except _DAMAGED as e:
                raise InputError(f"{path}: damaged trajectory file ({name}: {e})") from None
    return data


def _checked(data: dict[str, np.ndarray], key: str, path, shape: tuple, kinds: str = "fiu",
             finite: bool = False) -> np.ndarray:
    """``data[key]`` as float64 (the integer fields as their recorded type: int8, int16
    for ``assignment``) if its shape matches ``shape`` (None: any length) and its dtype
    kind is one of ``kinds``, else an InputError."""
    a = data[key]
    if a.dtype.kind not in kinds or a.ndim != len(shape) or any(
        want is not None and got != want for got, want in zip(a.shape, shape)
    ):
        want = "(" + ", ".join("any" if w is None else str(w) for w in shape) + ")"
        raise InputError(f"{path}: array {key!r} has shape {a.shape} of {a.dtype}, expected {want} numbers")
    integer = _INTEGER_FIELDS.get(key)
    out = a.astype(np.float64 if integer is None else integer, copy=False)
    if integer is not None and not np.array_equal(out, a):
        info = np.iinfo(integer)
        raise InputError(f"{path}: array {key!r} holds values outside {info.min}..{info.max}")
    if finite and not np.all(np.isfinite(out)):
        raise InputError(f"{path}: array {key!r} holds non-finite values")
    return out


def _json_text(data: dict[str, np.ndarray], key: str, path) -> Any:
    a = data[key]
    if a.shape != () or a.dtype.kind != "U":
        raise InputError(f"{path}: {key!r} must be JSON text, got an array of shape {a.shape} of {a.dtype}")
    value = parse_mapping(str(a), ".json", f"{path}: {key}")
    if not isinstance(value, dict):
        raise InputError(f"{path}: {key!r} must be a JSON object, got {type(value).__name__}")
    return value


def trajectory_from_arrays(data: dict[str, np.ndarray], path: str | Path = "trajectory") -> Trajectory:
    """The :class:`Trajectory` that :meth:`Trajectory.save` wrote as ``data`` (from
    :func:`read_npz`), every array checked; errors name ``path``."""
    missing = [k for k in ("t", "pursuers", "evader", "scenario") if k not in data]
    if missing:
        raise InputError(f"{path}: not an encircle trajectory (missing {', '.join(missing)})")
    try:
        sc = scenario_from_dict(_json_text(data, "scenario", path))
    except InputError as e:
        raise InputError(f"{path}: its scenario: {e}") from None
    meta = _json_text(data, "meta", path) if "meta" in data else {}
    t = _checked(data, "t", path, (None,), finite=True)
    T, n = t.shape[0], sc.pursuers.size
    if T < 1:
        raise InputError(f"{path}: the trajectory has no samples")
    known = {
        "pursuers": ((T, n, 2), True),
        "evader": ((T, 2), True),
        "encirclement_distance": ((T,), False),
        "phase": ((T,), False),
        "box": ((T, 4), False),
        "pursuer_velocities": ((T, n, 2), True),
        "evader_velocities": ((T, 2), True),
        "pursuer_accelerations": ((T, n, 2), True),
        "evader_accelerations": ((T, 2), True),
        "pursuer_headings": ((T, n), True),
        "evader_headings": ((T,), True),
    }
    if "evaders" in data:  # several evaders (m of them)
        m = sc.evader.size
        known |= {
            "evaders": ((T, m, 2), True),
            "evader_status": ((T, m), False),
            "assignment": ((T, n), False),
            "group_phase": ((T, m), False),
            "group_box": ((T, m, 4), False),
        }
    arrays = {k: _checked(data, k, path, shape, "iu" if k in _INTEGER_FIELDS else "fiu", finite)
              for k, (shape, finite) in known.items() if k in data}
    w = sc.world
    span = max(w.xmax - w.xmin, w.ymax - w.ymin)
    centre = np.array([(w.xmin + w.xmax) / 2, (w.ymin + w.ymax) / 2])
    for k in ("pursuers", "evader", "evaders"):
        if k in arrays and np.any(np.abs(arrays[k] - centre) > MAX_WORLD_SIZES * span):
            raise InputError(f"{path}: array {k!r} holds positions more than {MAX_WORLD_SIZES} world sizes "
                             "outside the scenario's world")
    ncell = len([k for k in data if k.startswith("cell_")])
    if any(f"cell_{i}" not in data for i in range(ncell)):
        raise InputError(f"{path}: the cells must be cell_0 .. cell_{ncell - 1}")
    cells = tuple(_checked(data, f"cell_{i}", path, (None, 2)) for i in range(ncell))
    return Trajectory(
        scenario=sc,
        t=t,
        pursuers=arrays["pursuers"],
        evader=arrays["evader"],
        encirclement_distance=arrays.get("encirclement_distance", np.full(T, np.nan)),
        phase=arrays.get("phase", np.full(T, -1, dtype=np.int8)),
        box=arrays.get("box", np.full((T, 4), np.nan)),
        cells=cells,
        meta=meta,
        **{k: arrays[k] for k in DERIVATIVE_FIELDS + SEVERAL_FIELDS if k in arrays},
    )


def load_trajectory(path: str | Path) -> Trajectory:
    """Read a trajectory written by :meth:`Trajectory.save` (or ``encircle run --save``);
    a damaged, foreign or oversized file is an InputError (see the module docstring)."""
    return trajectory_from_arrays(read_npz(path), path)
