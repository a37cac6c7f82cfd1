"""Unicycle / differential drive (the paper's mobile robots, §VII): state (x, y, θ),
inputs v [m/s] (forward speed) and ω [rad/s] (turn rate), held constant over a step.

Exact zero-order hold: with constant (v, ω) the robot drives a circular arc of
radius v/ω (a straight segment when ω = 0) — :func:`step` integrates it in closed form.

For |ωΔt| < π the arc lies in the triangle of its two ends and the intersection of the
end tangents, the *apex* :func:`arc_apex` (= p + vΔt·tan(φ/2)/φ·(cos θ, sin θ),
φ = ωΔt): an arc is inside a convex polygon whenever those three points are.
"""

from __future__ import annotations

import math

__all__ = ["arc_apex", "sinc_terms", "step"]


def sinc_terms(phi: float) -> tuple[float, float]:
    """(sin φ / φ, (1 − cos φ) / φ), with their series near φ = 0."""
    if abs(phi) < 1e-4:
        p2 = phi * phi
        return 1.0 - p2 / 6.0 + p2 * p2 / 120.0, phi / 2.0 - phi * p2 / 24.0
    return math.sin(phi) / phi, (1.0 - math.cos(phi)) / phi


def step(x: float, y: float, theta: float, v: float, omega: float, dt: float) -> tuple[float, float, float]:
    """Pose after driving (v, ω) for ``dt`` [s]: the exact arc."""
    phi = omega * dt
    s, c = sinc_terms(phi)
    d = v * dt
    ct, st = math.cos(theta), math.sin(theta)
    # Rotate the body-frame displacement (d·sinφ/φ, d·(1−cosφ)/φ) by θ.
    return x + d * (s * ct - c * st), y + d * (s * st + c * ct), theta + phi


def arc_apex(x: float, y: float, theta: float, v: float, omega: float, dt: float) -> tuple[float, float]:
    """Intersection of the arc's end tangents (requires |ωΔt| < π)."""
    phi = omega * dt
    f = 0.5 if abs(phi) < 1e-6 else math.tan(0.5 * phi) / phi
    d = v * dt * f
    return x + d * math.cos(theta), y + d * math.sin(theta)
