"""``blockade``: the project's own pursuer, built on OA-ECBVC's cells and safe sets.

Each rule, what it borrows, and why (the numbers: docs/strongest.md, measured on the
tuning seeds 1000–1009, disjoint from the evaluation seeds 0–99):

==============================  =========================================================
rule                            source
==============================  =========================================================
E shrinks from the first step   Eq. (15) applied in both phases: Δ(t+Δt) =
                                max(Δ_min, min(Δ(t) − D, Eq. 8)), D = ``shrink_gain`` ·
                                v_p,max·Δt (ALGORITHM.md §4). A pursuer held behind an
                                obstacle can then never keep E open (measured: 10 % of
                                forest layouts froze with Eq. 8 alone).
cell term C_i                   the centroid of V_i = S_i ∩ E (Eqs. 13–14), or, for an
                                empty V_i, the point of S_i nearest p_e (ALGORITHM.md §3):
                                :func:`encircle.cells.pursuer_cells_kernel`
intercept point                 p_e + v̂_e T_i, T_i the smallest T ≤ ``lead_max`` with
                                ‖p_e + v̂_e T − p_i‖ = v_p,max T (constant-velocity
                                interception), v̂_e the evader's last observed velocity
gap blocking                    the heading to the intercept point turned by
                                β_i = clip(``spread`` · (g⁺_i − g⁻_i)/2, ±π/2) toward the
                                wider angular gap about p_e (SH's gaps, ALGORITHM.md §6),
                                so the team closes the hull's open side instead of trailing
blend                           heading = unit((1 − w) · blocking + w · unit(C_i − p_i)),
                                w = ``cell_weight``
safety                          the step p_i + v_p,max Δt · heading projected into
                                S_i ∩ R_i (ALGORITHM.md §2, :mod:`.safety`): the same
                                convex safe set as every OA-ECBVC step, so no pursuer can
                                collide with an obstacle or another pursuer
==============================  =========================================================
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..cells import eq8_half, pursuer_cells_kernel
from ..core import Observation
from ..errors import InputError
from .base import register
from .safety import ProjectedPursuer

__all__ = ["Blockade", "gap_turns", "intercept_times"]


def intercept_times(
    pursuers: np.ndarray, evader: np.ndarray, velocity: np.ndarray, speed: float, cap: float
) -> np.ndarray:
    """(n,) the smallest T ∈ [0, cap] [s] with ‖p_e + v T − p_i‖ = speed · T, or ``cap``
    when the evader cannot be intercepted sooner (it is as fast or the root is later).

    pursuers : (n, 2) [m]; evader, velocity : (2,) [m], [m/s]; speed : v_p,max [m/s].
    """
    r = evader[None, :] - pursuers
    a = float(velocity @ velocity) - speed * speed
    b = 2.0 * (r @ velocity)
    c = (r * r).sum(axis=1)
    if abs(a) < 1e-12:
        t = np.where(b < 0.0, -c / np.minimum(b, -1e-300), np.inf)
    else:
        disc = np.maximum(b * b - 4.0 * a * c, 0.0)
        # a < 0 (a slower evader): the positive root is (−b − √disc)/(2a).
        t = (-b - np.sqrt(disc)) / (2.0 * a) if a < 0.0 else np.full(len(c), np.inf)
    return np.clip(np.where(np.isfinite(t) & (t >= 0.0), t, cap), 0.0, cap)


def gap_turns(pursuers: np.ndarray, evader: np.ndarray) -> np.ndarray:
    """(n,) g⁺_i − g⁻_i [rad]: the angular gap about p_e to the counter-clockwise
    neighbour minus the gap to the clockwise one (SH's Δ_i, ALGORITHM.md §6); 0 for n < 2."""
    n = len(pursuers)
    if n < 2:
        return np.zeros(n)
    d = pursuers - evader
    theta = np.arctan2(d[:, 1], d[:, 0])
    order = np.argsort(theta, kind="mergesort")
    s = theta[order]
    ccw = (np.roll(s, -1) - s) % (2.0 * math.pi)
    cw = (s - np.roll(s, 1)) % (2.0 * math.pi)
    out = np.empty(n)
    out[order] = ccw - cw
    return out


@register
class Blockade(ProjectedPursuer):
    """OA-ECBVC cells with Eq. (15) from the first step, interception and gap blocking."""

    name = "blockade"
    summary = "the project's own: shrink E from step one, intercept and block the widest gap, inside S_i"

    @dataclass(frozen=True)
    class Params(ProjectedPursuer.Params):
        """shrink_gain: D of Eq. (15) = shrink_gain · v_p,max · Δt [-], applied from the
        first step; min_box_half: Δ_min [m], None for r_c/√2; lead_max: cap on the
        interception time T_i [s] (0: aim at p_e itself); spread: gain of the turn toward
        the wider angular gap [-]; cell_weight: w, weight of the OA-ECBVC cell term in
        the heading [-] (0: none, 1: OA-ECBVC's goal only)."""

        shrink_gain: float = 4.0
        min_box_half: float | None = None
        lead_max: float = 2.0
        spread: float = 0.0
        cell_weight: float = 0.0

        def __post_init__(self):
            super().__post_init__()
            if not self.shrink_gain > 0:
                raise InputError(f"shrink_gain: must be positive, got {self.shrink_gain}")
            if self.min_box_half is not None and not self.min_box_half > 0:
                raise InputError(f"min_box_half: must be positive, got {self.min_box_half}")
            if not self.lead_max >= 0:
                raise InputError(f"lead_max: must be non-negative, got {self.lead_max}")
            if not self.spread >= 0:
                raise InputError(f"spread: must be non-negative, got {self.spread}")
            if not 0 <= self.cell_weight <= 1:
                raise InputError(f"cell_weight: must be in [0, 1], got {self.cell_weight}")

    def reset(self, scene, rng):
        super().reset(scene, rng)
        sc = scene.scenario
        self._speed = float(sc.pursuers.max_speed)
        self._dt = float(sc.dt)
        self._min_half = self.params.min_box_half or sc.capture_radius / math.sqrt(2.0)
        self._shrink = self.params.shrink_gain * self._speed * self._dt
        self.half = eq8_half(sc.pursuers.positions, sc.evader.positions[0])
        self._last_evader: np.ndarray | None = None

    def _box(self, obs: Observation) -> np.ndarray:
        """E of Eq. (15), shrinking from the first step (never wider than Eq. 8)."""
        hx, hy = eq8_half(obs.pursuers, obs.evader)
        lo, d = self._min_half, self._shrink
        self.half = (max(lo, min(self.half[0] - d, hx)), max(lo, min(self.half[1] - d, hy)))
        e = obs.evader
        return np.array([e[0] - self.half[0], e[1] - self.half[1], e[0] + self.half[0], e[1] + self.half[1]])

    def desired(self, obs: Observation) -> np.ndarray:
        p, e = obs.pursuers, obs.evader
        velocity = np.zeros(2) if self._last_evader is None else (e - self._last_evader) / self._dt
        self._last_evader = e.copy()
        t = intercept_times(p, e, velocity, self._speed, self.params.lead_max)
        aim = e[None, :] + t[:, None] * velocity[None, :] - p
        aim /= np.maximum(np.hypot(aim[:, 0], aim[:, 1]), 1e-12)[:, None]
        beta = np.clip(self.params.spread * 0.5 * gap_turns(p, e), -math.pi / 2, math.pi / 2)
        c, s = np.cos(beta), np.sin(beta)
        heading = np.column_stack([c * aim[:, 0] - s * aim[:, 1], s * aim[:, 0] + c * aim[:, 1]])
        w = self.params.cell_weight
        if w > 0.0:
            _, goals, _ = pursuer_cells_kernel(p, self._radii, e, self._box(obs), self._obstacles)
            to_cell = goals - p
            norm = np.hypot(to_cell[:, 0], to_cell[:, 1])
            to_cell = np.where(norm[:, None] > 1e-12, to_cell / np.maximum(norm, 1e-12)[:, None], 0.0)
            heading = (1.0 - w) * heading + w * to_cell
        else:
            self._box(obs)  # keep E's Eq. (15) recursion current
        norm = np.hypot(heading[:, 0], heading[:, 1])
        heading /= np.maximum(norm, 1e-12)[:, None]
        # Near the goal the step ends at the intercept point, not beyond it.
        reach = np.minimum(self._reach, np.hypot(*(e[None, :] - p).T))
        return p + heading * reach[:, None]
