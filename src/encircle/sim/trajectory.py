"""A recorded trial: positions over time, saved to and loaded from ``.npz``."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..world.scenario import Scenario, scenario_from_dict

__all__ = ["DERIVATIVE_FIELDS", "SEVERAL_FIELDS", "Trajectory", "load_trajectory"]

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
        the final cells, and the scenario (and run metadata) as JSON text."""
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
        np.savez_compressed(path, **arrays)  # type: ignore[arg-type]  # the stub types a keyword allow_pickle


def load_trajectory(path: str | Path) -> Trajectory:
    """Read a trajectory written by :meth:`Trajectory.save` (or ``encircle run --save``)."""
    try:
        with np.load(path, allow_pickle=False) as z:
            data = {k: z[k] for k in z.files}
    except (OSError, ValueError) as e:
        raise InputError(f"{path}: not a readable trajectory file ({e})") from None
    missing = [k for k in ("t", "pursuers", "evader", "scenario") if k not in data]
    if missing:
        raise InputError(f"{path}: not an encircle trajectory (missing {', '.join(missing)})")
    sc = scenario_from_dict(json.loads(str(data["scenario"])))
    T = data["t"].shape[0]
    ncell = len([k for k in data if k.startswith("cell_")])
    return Trajectory(
        scenario=sc,
        t=data["t"],
        pursuers=data["pursuers"],
        evader=data["evader"],
        encirclement_distance=data.get("encirclement_distance", np.full(T, np.nan)),
        phase=data.get("phase", np.full(T, -1, dtype=np.int8)),
        box=data.get("box", np.full((T, 4), np.nan)),
        cells=tuple(data[f"cell_{i}"] for i in range(ncell)),
        meta=json.loads(str(data["meta"])) if "meta" in data else {},
        **{k: data[k] for k in DERIVATIVE_FIELDS + SEVERAL_FIELDS if k in data},
    )
