"""Velocity commands ↔ steps of the single integrator, exactly.

A planner decides the next position p⁺ (the clamped step of Eqs. 16–17); a robot base
is sent a velocity v and integrates p + v·Δt. :func:`landing_velocity` picks, among the
floats next to (p⁺ − p)/Δt, one whose Euler step :func:`integrate` lands on p⁺ bit for
bit, so a loop closed over velocity messages replays the centralised simulation exactly
(the OA-ECBVC loop amplifies round-off in some scenes, e.g. the tunnel). Pure numpy;
no DDS import.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["SPEED_SLACK", "integrate", "landing_velocity", "saturate"]

#: Relative slack on the top speed before a velocity is scaled down (round-off only).
SPEED_SLACK = 1e-12


def integrate(p: np.ndarray, v: np.ndarray, dt: float) -> np.ndarray:
    """p + v·Δt, component-wise in float64 ((2,) or (k, 2))."""
    return p + v * dt


def landing_velocity(p: np.ndarray, target: np.ndarray, dt: float, max_ulps: int = 8) -> np.ndarray:
    """(2,) velocity [m/s] whose :func:`integrate` step from ``p`` lands on ``target``.

    Searches up to ``max_ulps`` floats either side of (target − p)/Δt per component;
    keeps the plain quotient when none lands exactly (the error is then one ulp).
    """
    p = np.asarray(p, dtype=np.float64)
    target = np.asarray(target, dtype=np.float64)
    v = (target - p) / dt
    for c in range(v.shape[0]):
        if p[c] + v[c] * dt == target[c]:
            continue
        up = down = v[c]
        for _ in range(max_ulps):
            up, down = np.nextafter(up, math.inf), np.nextafter(down, -math.inf)
            if p[c] + up * dt == target[c]:
                v[c] = up
                break
            if p[c] + down * dt == target[c]:
                v[c] = down
                break
    return v


def saturate(v: np.ndarray, max_speed: float) -> np.ndarray:
    """v scaled to ``max_speed`` when faster (beyond round-off, :data:`SPEED_SLACK`)."""
    speed = math.hypot(float(v[0]), float(v[1]))
    if speed > max_speed * (1.0 + SPEED_SLACK):
        return v * (max_speed / speed)
    return v
