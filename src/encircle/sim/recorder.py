"""The recorded trajectory of one trial, sample by sample (:class:`Recorder`)."""

from __future__ import annotations

import numpy as np

from ..control.base import Mover
from ..core import Plan
from ..world.scenario import Scenario
from .trajectory import Trajectory

__all__ = ["Recorder"]

class Recorder:
    """The trajectory of one trial, sample by sample, in arrays sized for ``max_steps``.

    Per sample k: positions, d_e (Eq. 1, from the true positions), the phase and box of
    the pursuers' plan made at k (−1 / NaN at the last sample, which has no plan), and
    each mover's :meth:`~encircle.control.base.Mover.derivatives`.
    """

    def __init__(self, movers: tuple[Mover, Mover], max_steps: int):
        size = max_steps + 1
        n = movers[0].positions.shape[0]
        m = movers[1].positions.shape[0]
        self.movers = movers
        #: Several evaders: every evader, its status, each pursuer's evader and each
        #: evader's group phase and box per sample (None with one evader).
        self.several: dict[str, np.ndarray] | None = None
        if m > 1:
            self.several = {
                "evaders": np.empty((size, m, 2)),
                "evader_status": np.zeros((size, m), dtype=np.int8),
                "assignment": np.full((size, n), -1, dtype=np.int16),
                "group_phase": np.full((size, m), -1, dtype=np.int8),
                "group_box": np.full((size, m, 4), np.nan),
            }
        self.pursuers = np.empty((size, n, 2))
        self.evader = np.empty((size, 2))
        self.encirclement_distance = np.empty(size)
        self.phase = np.full(size, -1, dtype=np.int8)
        self.box = np.full((size, 4), np.nan)
        self.derivatives: dict[str, np.ndarray] = {}
        for side, mover in zip(("pursuer", "evader"), movers):
            for name, value in mover.derivatives().items():
                self.derivatives[f"{side}_{name}"] = np.zeros((size, *np.shape(value)))
        self.samples = 0

    def sample(self, k: int, pursuers: np.ndarray, evader: np.ndarray, encirclement_distance: float) -> None:
        """Record sample ``k`` (after the move into it)."""
        self.pursuers[k] = pursuers
        self.evader[k] = evader
        self.encirclement_distance[k] = encirclement_distance
        if self.derivatives:
            for side, mover in zip(("pursuer", "evader"), self.movers):
                for name, value in mover.derivatives().items():
                    self.derivatives[f"{side}_{name}"][k] = value
        self.samples = k + 1

    def sample_several(self, k: int, evaders: np.ndarray, status: np.ndarray) -> None:
        """Record every evader and its status at sample ``k`` (several evaders)."""
        assert self.several is not None
        self.several["evaders"][k] = evaders
        self.several["evader_status"][k] = status

    def plan(self, k: int, pursuer_plan: Plan) -> None:
        """Record the phase and box of the pursuers' plan made at sample ``k`` (and, with
        several evaders, the assignment and each group's phase and box)."""
        info = pursuer_plan.info
        self.phase[k] = info.get("phase", -1)
        if "box" in info:
            self.box[k] = info["box"]
        if self.several is not None:
            for key, info_key in (("assignment", "assignment"), ("group_phase", "phases"), ("group_box", "boxes")):
                if info_key in info:
                    self.several[key][k] = info[info_key]

    def trajectory(
        self, scenario: Scenario, cells: tuple[np.ndarray, ...] = (), meta: dict | None = None
    ) -> Trajectory:
        T = self.samples
        return Trajectory(
            scenario=scenario,
            t=np.round(np.arange(T) * scenario.dt, 9),
            pursuers=self.pursuers[:T],
            evader=self.evader[:T],
            encirclement_distance=self.encirclement_distance[:T],
            phase=self.phase[:T],
            box=self.box[:T],
            cells=cells,
            meta=dict(meta or {}),
            **{k: (v[:T] if k.startswith("pursuer") else v[:T, 0]) for k, v in self.derivatives.items()},
            **{k: v[:T] for k, v in (self.several or {}).items()},
        )
