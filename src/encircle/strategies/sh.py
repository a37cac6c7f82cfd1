"""``sh``: surrounding and hunting (Fang, Wang, Xie, Chen, IEEE T-Cyb 2022; ALGORITHM.md §6).

Equation-to-code map (:func:`sh_kernel`, compiled; the strategy and the batched engine
:mod:`encircle.batch` call it through :func:`sh_desired`)
------------------------------------------------------------------------------------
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
from numba import njit

from ..core import Observation
from ..geometry.exact import numpy_sum
from .base import builtin
from .safety import ProjectedPursuer

__all__ = ["SurroundHunt", "sh_desired", "sh_kernel", "sh_velocities"]


def sh_velocities(
    pursuers: np.ndarray, evader: np.ndarray, max_speed: float, deviation: float = math.pi / 2, gain: float = 1.0
):
    """The SH law: velocities (n, 2) [m/s] and the deviation angles β (n,) [rad].

    pursuers : (n, 2) [m]; evader : (2,) [m]; max_speed : v_p,max [m/s];
    deviation : λ [rad]; gain : k [-]. A pursuer on the evader (ρ = 0) gets zero velocity.
    (:func:`sh_kernel`, compiled.)
    """
    p = np.ascontiguousarray(pursuers, dtype=np.float64)
    e = np.ascontiguousarray(evader, dtype=np.float64)
    return sh_kernel(p, e, float(max_speed), float(deviation), float(gain))


@njit(cache=True, error_model="numpy")
def sh_kernel(pursuers, evader, max_speed, deviation, gain):
    """:func:`sh_velocities` compiled: (v (n, 2) [m/s], β (n,) [rad]); the strategy and
    the batched engine (:mod:`encircle.batch`) call it. The gaps come from a stable
    insertion sort of θ (numpy's stable argsort), the sum of ρ in numpy's order."""
    n = pursuers.shape[0]
    rel_x = np.empty(n)
    rel_y = np.empty(n)
    rho = np.empty(n)
    theta = np.empty(n)
    for i in range(n):
        rel_x[i] = pursuers[i, 0] - evader[0]
        rel_y[i] = pursuers[i, 1] - evader[1]
        rho[i] = math.hypot(rel_x[i], rel_y[i])
        theta[i] = math.atan2(rel_y[i], rel_x[i])
    delta = np.zeros(n)
    distance_factor = np.ones(n)
    if n >= 2:
        order = np.arange(n)
        for i in range(1, n):  # stable: equal angles keep their index order
            j = i
            while j > 0 and theta[order[j - 1]] > theta[order[j]]:
                order[j - 1], order[j] = order[j], order[j - 1]
                j -= 1
        two_pi = 2.0 * math.pi
        ahead = np.empty(n)  # sorted gaps, summing to 2π
        for r in range(n - 1):
            ahead[r] = theta[order[r + 1]] - theta[order[r]]
        ahead[n - 1] = (theta[order[0]] + two_pi) - theta[order[n - 1]]
        total = numpy_sum(rho, n)
        exponent = math.log(2.0) / math.log(n)
        for r in range(n):
            i = order[r]
            delta[i] = ahead[r] - ahead[r - 1]  # g⁺_i − g⁻_i (r − 1 = −1 wraps)
            distance_factor[i] = math.sin(math.pi * (rho[i] / total) ** exponent)
    v = np.zeros((n, 2))
    beta = np.empty(n)
    for i in range(n):
        surround_factor = abs(delta[i]) / (4.0 * math.pi)
        beta[i] = deviation * (1.0 - math.exp(-gain * surround_factor * distance_factor[i]))
        if rho[i] <= 0.0:
            continue  # on the evader: no direction
        safe_rho = rho[i] if rho[i] > 0.0 else 1.0  # NaN: as numpy's where(ρ > 0, ρ, 1)
        d = delta[i]
        sign = 1.0 if d > 0.0 else (-1.0 if d < 0.0 else (0.0 if d == 0.0 else math.nan))
        radial_x = -rel_x[i] / safe_rho  # u_i = (p_e − p_i)/ρ_i
        radial_y = -rel_y[i] / safe_rho
        tangent_x = -rel_y[i] / safe_rho  # CCW about p_e
        tangent_y = rel_x[i] / safe_rho
        c = math.cos(beta[i])
        s = sign * math.sin(beta[i])
        v[i, 0] = max_speed * (c * radial_x + s * tangent_x)
        v[i, 1] = max_speed * (c * radial_y + s * tangent_y)
    return v, beta


@njit(cache=True, error_model="numpy")
def sh_desired(pursuers, evader, max_speed, deviation, gain, horizon):
    """(n, 2) [m]: each pursuer one look-ahead ``horizon`` [s] along its SH velocity."""
    v, _ = sh_kernel(pursuers, evader, max_speed, deviation, gain)
    out = np.empty_like(pursuers)
    for i in range(pursuers.shape[0]):
        out[i, 0] = pursuers[i, 0] + v[i, 0] * horizon
        out[i, 1] = pursuers[i, 1] + v[i, 1] * horizon
    return out


@builtin("sh")
class SurroundHunt(ProjectedPursuer):
    """Angle-based surrounding and hunting, each step projected into S_i."""

    LOOKAHEAD: ClassVar[dict[str, float]] = {"triple": 1.0, "unicycle": 2.0}

    def desired(self, obs: Observation):
        p = self.params
        return sh_desired(
            np.ascontiguousarray(obs.pursuers, dtype=np.float64), np.ascontiguousarray(obs.evader, dtype=np.float64),
            self._reach / self._horizon, float(p.deviation), float(p.gain), self._horizon,
        )
