"""``blockade``: the project's own pursuer, built on OA-ECBVC's cells and safe sets.

Each rule, what it borrows, and why (the numbers: docs/strongest.md, measured on the
tuning seeds 1000–1049, disjoint from the evaluation seeds 0–99):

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
                                ‖p_e + v̂_e T − p_i‖ = v_p,max T + r_c (constant-velocity
                                interception to within the capture radius; + 0 with
                                ``lead_radius`` false), v̂_e the evader's last observed
                                velocity
escape blocking                 + ``escape_weight`` · unit(−∇_{p_i} J), J = ½ Σ_θ max(0,
                                ρ(θ) − L(θ))²: ρ(θ) how far the evader can run straight
                                along θ before any pursuer can be within r_c of it (the
                                Apollonius-type dominance region of a faster pursuer,
                                v_p > v_e), L(θ) the room to the escape window along θ.
                                Each escape direction is charged to the pursuer that
                                bounds it, which turns to cut it off (:func:`escape_gradient`:
                                area minimisation as in AM, Huang 2011 and Zhou et al.
                                2016, on the faster pursuers' dominance region and only
                                over the directions that lead out)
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
from typing import ClassVar

import numpy as np

from ..cells import eq8_half, pursuer_cells_kernel
from ..core import Observation
from .base import builtin
from .safety import ProjectedPursuer

__all__ = ["Blockade", "escape_gradient", "gap_turns", "intercept_times"]


def intercept_times(
    pursuers: np.ndarray, evader: np.ndarray, velocity: np.ndarray, speed: float, cap: float, radius: float = 0.0
) -> np.ndarray:
    """(n,) the smallest T ∈ [0, cap] [s] with ‖p_e + v T − p_i‖ = speed · T + ``radius``
    (the moment pursuer i can be within ``radius`` of an evader keeping velocity v), 0 for
    a pursuer already that close, or ``cap`` when the evader cannot be intercepted sooner
    (it is as fast or the root is later).

    pursuers : (n, 2) [m]; evader, velocity : (2,) [m], [m/s]; speed : v_p,max [m/s].
    """
    r = evader[None, :] - pursuers
    a = float(velocity @ velocity) - speed * speed
    b = 2.0 * (r @ velocity - speed * radius)
    c = (r * r).sum(axis=1) - radius * radius
    if abs(a) < 1e-12:
        t = np.where(b < 0.0, -c / np.minimum(b, -1e-300), np.inf)
    else:
        disc = np.maximum(b * b - 4.0 * a * c, 0.0)
        # a < 0 (a slower evader): the positive root is (−b − √disc)/(2a).
        t = (-b - np.sqrt(disc)) / (2.0 * a) if a < 0.0 else np.full(len(c), np.inf)
    t = np.where(c <= 0.0, 0.0, t)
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


def dominance_radii(pursuers: np.ndarray, evader: np.ndarray, ratio: float, capture_radius: float, u: np.ndarray):
    """(n, M) ρ_i(θ_j) [m]: how far the evader can run straight along u_j before pursuer i,
    at ``ratio`` = v_p / v_e > 1 times its speed, could be within ``capture_radius`` of it:
    the positive root of ‖w_i − ρ u_j‖ = r_c + k ρ, w_i = p_i − p_e (0 for a pursuer
    already within r_c). u : (M, 2) unit directions."""
    w = pursuers - evader[None, :]
    b = w @ u.T + capture_radius * ratio
    a = 1.0 - ratio * ratio
    c = np.maximum((w * w).sum(axis=1) - capture_radius * capture_radius, 0.0)[:, None]
    return np.maximum((b - np.sqrt(b * b - a * c)) / a, 0.0)


def escape_gradient(
    pursuers: np.ndarray, evader: np.ndarray, ratio: float, capture_radius: float, u: np.ndarray, room: np.ndarray
) -> np.ndarray:
    """(n, 2) ∇_{p_i} J of the escape excess J = ½ Σ_j max(0, ρ(θ_j) − L_j)², ρ(θ) =
    min_i ρ_i(θ) (:func:`dominance_radii`) the evader's straight-run dominance along u_j
    and L_j = ``room`` the distance to the escape window along it: the directions along
    which the evader reaches the window before any pursuer can reach it. Each direction's
    excess is charged to the pursuer that bounds it; −∇ moves that pursuer to cut it."""
    rho = dominance_radii(pursuers, evader, ratio, capture_radius, u)
    owner = np.argmin(rho, axis=0)
    j = np.arange(u.shape[0])
    r = rho[owner, j]
    excess = np.maximum(r - room, 0.0)
    grad = np.zeros_like(pursuers)
    hot = excess > 0.0
    if not hot.any():
        return grad
    # implicit differentiation of F(ρ, w) = ‖w − ρu‖ − r_c − kρ = 0
    q = pursuers[owner[hot]] - evader[None, :] - r[hot, None] * u[hot]
    qn = np.maximum(np.hypot(q[:, 0], q[:, 1]), 1e-12)
    d_rho = (q / qn[:, None]) / ((u[hot] * q).sum(axis=1) / qn + ratio)[:, None]
    np.add.at(grad, owner[hot], excess[hot, None] * d_rho)
    return grad


def window_room(evader: np.ndarray, u: np.ndarray, window) -> np.ndarray:
    """(M,) the distance from the evader along each unit u_j to the edge of ``window``."""
    with np.errstate(divide="ignore", invalid="ignore"):
        tx = np.where(u[:, 0] > 0, (window.xmax - evader[0]) / u[:, 0], (window.xmin - evader[0]) / u[:, 0])
        ty = np.where(u[:, 1] > 0, (window.ymax - evader[1]) / u[:, 1], (window.ymin - evader[1]) / u[:, 1])
    return np.maximum(np.minimum(np.where(u[:, 0] == 0, np.inf, tx), np.where(u[:, 1] == 0, np.inf, ty)), 0.0)


#: Directions θ_j sampled by the escape term (every 5°).
ESCAPE_DIRECTIONS = 72


@builtin("blockade")
class Blockade(ProjectedPursuer):
    """Interception bent toward the escape routes each pursuer bounds, E shrinking by
    Eq. (15) from the first step, every step projected into S_i."""

    LOOKAHEAD: ClassVar[dict[str, float]] = {"triple": 1.0, "unicycle": 4.0}

    def reset(self, scene, rng):
        super().reset(scene, rng)
        sc = scene.scenario
        self._speed = float(sc.pursuers.max_speed)
        self._dt = float(sc.dt)
        self._min_half = self.params.min_box_half or sc.capture_radius / math.sqrt(2.0)
        self._shrink = self.params.shrink_gain * self._speed * self._dt
        self.half = eq8_half(sc.pursuers.positions, sc.evader.positions[0])
        self._last_evader: np.ndarray | None = None
        self._ratio = self._speed / float(sc.evader.max_speed)  # a scenario's speeds are positive
        self._window = sc.escape or sc.world
        self._capture = float(sc.capture_radius)
        theta = np.arange(ESCAPE_DIRECTIONS) * (2.0 * math.pi / ESCAPE_DIRECTIONS)
        self._u = np.column_stack([np.cos(theta), np.sin(theta)])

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
        radius = self._capture if self.params.lead_radius else 0.0
        t = intercept_times(p, e, velocity, self._speed, self.params.lead_max, radius)
        aim = e[None, :] + t[:, None] * velocity[None, :] - p
        aim /= np.maximum(np.hypot(aim[:, 0], aim[:, 1]), 1e-12)[:, None]
        if self.params.escape_weight > 0.0 and self._ratio > 1.0:
            room = window_room(e, self._u, self._window)
            g = -escape_gradient(p, e, self._ratio, self._capture, self._u, room)
            gn = np.hypot(g[:, 0], g[:, 1])
            aim += self.params.escape_weight * np.where(gn[:, None] > 0.0, g / np.maximum(gn, 1e-300)[:, None], 0.0)
        heading = aim
        if self.params.spread > 0.0:
            beta = np.clip(self.params.spread * 0.5 * gap_turns(p, e), -math.pi / 2, math.pi / 2)
            c, s = np.cos(beta), np.sin(beta)
            heading = np.column_stack([c * aim[:, 0] - s * aim[:, 1], s * aim[:, 0] + c * aim[:, 1]])
        w = self.params.cell_weight
        if w > 0.0:  # E (Eq. 15) is only read here, and cell_weight is fixed for the trial
            _, goals, _ = pursuer_cells_kernel(p, self._radii, e, self._box(obs), self._obstacles)
            to_cell = goals - p
            norm = np.hypot(to_cell[:, 0], to_cell[:, 1])
            to_cell = np.where(norm[:, None] > 1e-12, to_cell / np.maximum(norm, 1e-12)[:, None], 0.0)
            heading = (1.0 - w) * heading + w * to_cell
        norm = np.hypot(heading[:, 0], heading[:, 1])
        heading /= np.maximum(norm, 1e-12)[:, None]
        # Near the goal the step ends at the intercept point, not beyond it.
        reach = np.minimum(self._reach, np.hypot(*(e[None, :] - p).T))
        return p + heading * reach[:, None]
