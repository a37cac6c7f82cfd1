"""``sh``: surrounding and hunting (Fang, Wang, Xie, Chen, IEEE T-Cyb 2022; ALGORITHM.md §6).

Equation-to-code map (:func:`sh_velocities`)
--------------------------------------------
=============================================  ===========================================
(ρ_i, θ_i) polar coordinates of p_i − p_e      ``rho``, ``theta``
g⁺_i, g⁻_i gaps to the CCW / CW neighbour      ``gap_ccw``, ``gap_cw`` (after sorting θ)
Δ_i = g⁺_i − g⁻_i                              ``delta``
C_i = sin(π (ρ_i / Σρ)^(ln 2 / ln n))          ``distance_factor``
S_i = |Δ_i| / (4π)                             ``surround_factor``
β_i = λ (1 − exp(−k S_i C_i))                  ``beta`` (λ = ``deviation``, k = ``gain``)
v_i = v_max [cos β_i u_i + sgn(Δ_i) sin β_i t_i]  u_i = (p_e − p_i)/ρ_i, t_i the CCW tangent
=============================================  ===========================================

The original has no obstacle handling (the paper compares in free space); here each step
is projected into S_i (:mod:`encircle.strategies.safety`), ``safe=false`` runs it raw.
With one pursuer there are no gaps (Δ = 0) and it heads straight at the evader.
"""

from __future__ import annotations

import math
from typing import ClassVar

import numpy as np

from ..core import Observation
from .base import builtin
from .safety import ProjectedPursuer

__all__ = ["SurroundHunt", "sh_velocities"]


def sh_velocities(
    pursuers: np.ndarray, evader: np.ndarray, max_speed: float, deviation: float = math.pi / 2, gain: float = 1.0
):
    """The SH law: velocities (n, 2) [m/s] and the deviation angles β (n,) [rad].

    pursuers : (n, 2) [m]; evader : (2,) [m]; max_speed : v_p,max [m/s];
    deviation : λ [rad]; gain : k [-]. A pursuer on the evader (ρ = 0) gets zero velocity.
    """
    rel = pursuers - evader
    rho = np.hypot(rel[:, 0], rel[:, 1])
    theta = np.arctan2(rel[:, 1], rel[:, 0])
    n = len(pursuers)
    two_pi = 2.0 * math.pi
    if n >= 2:
        order = np.argsort(theta, kind="stable")
        th = theta[order]
        ahead = np.append(th[1:], th[0] + two_pi) - th  # sorted gaps, summing to 2π
        gap_ccw = np.empty(n)
        gap_ccw[order] = ahead
        gap_cw = np.empty(n)
        gap_cw[order] = np.roll(ahead, 1)
        delta = gap_ccw - gap_cw
        distance_factor = np.sin(math.pi * (rho / rho.sum()) ** (math.log(2.0) / math.log(n)))
    else:
        delta = np.zeros(n)
        distance_factor = np.ones(n)
    surround_factor = np.abs(delta) / (4.0 * math.pi)
    beta = deviation * (1.0 - np.exp(-gain * surround_factor * distance_factor))
    safe_rho = np.where(rho > 0.0, rho, 1.0)
    radial = -rel / safe_rho[:, None]  # u_i = (p_e − p_i)/ρ_i
    tangent = np.column_stack([-rel[:, 1], rel[:, 0]]) / safe_rho[:, None]  # CCW about p_e
    v = max_speed * (np.cos(beta)[:, None] * radial + (np.sign(delta) * np.sin(beta))[:, None] * tangent)
    v[rho <= 0.0] = 0.0
    return v, beta


@builtin("sh")
class SurroundHunt(ProjectedPursuer):
    """Angle-based surrounding and hunting, each step projected into S_i."""

    LOOKAHEAD: ClassVar[dict[str, float]] = {"triple": 1.0, "unicycle": 2.0}

    def desired(self, obs: Observation):
        p = self.params
        v, _ = sh_velocities(obs.pursuers, obs.evader, self._reach / self._horizon, p.deviation, p.gain)
        return obs.pursuers + v * self._horizon
