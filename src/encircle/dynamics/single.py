"""Single integrator (paper Eq. 16): ṗ = v, with the velocity v [m/s] as the input.

Held over a step Δt, the exact step is p⁺ = p + v·Δt (:func:`step`). A velocity
command that must land a robot on a chosen next position p⁺ bit for bit — a robot base
integrating velocity messages that replays a simulation exactly — is
:func:`landing_velocity`: among the floats next to (p⁺ − p)/Δt it picks one whose
:func:`step` lands on p⁺ (the OA-ECBVC loop amplifies round-off in some scenes, e.g.
the tunnel). :func:`saturate` caps a commanded speed at the robot's top speed.

The controller that picks v (the clamp toward the goal, Eqs. 16–17 corrected) is
:mod:`encircle.control.clamp`.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["SPEED_SLACK", "landing_velocity", "saturate", "step"]

#: Relative slack on the top speed before a velocity is scaled down (round-off only).
SPEED_SLACK = 1e-12


def step(p: np.ndarray, v: np.ndarray, dt: float) -> np.ndarray:
    """p + v·Δt: positions (2,) or (k, 2) [m] after holding ``v`` [m/s] for ``dt`` [s]."""
    return p + v * dt


def landing_velocity(p: np.ndarray, target: np.ndarray, dt: float, max_ulps: int = 8) -> np.ndarray:
    """(2,) velocity [m/s] whose :func:`step` from ``p`` (2,) lands on ``target`` (2,) [m].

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
    """v (2,) [m/s] scaled to ``max_speed`` when faster (beyond round-off, :data:`SPEED_SLACK`)."""
    speed = math.hypot(float(v[0]), float(v[1]))
    if speed > max_speed * (1.0 + SPEED_SLACK):
        return v * (max_speed / speed)
    return v
