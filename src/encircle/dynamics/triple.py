"""Triple integrator (paper Eq. 18): ṗ = v, v̇ = a, ȧ = j, with jerk j as the input.

State layout, per robot: x = [p_x, p_y, v_x, v_y, a_x, a_y] (positions [m], velocities
[m/s], accelerations [m/s²]); input u = [j_x, j_y] [m/s³], held constant over each
step Δt (zero-order hold).

Exact ZOH discretisation: the continuous matrix A_c is nilpotent (A_c³ = 0), so
``expm(A_c Δt) = I + A_c Δt + A_c² Δt²/2`` and ``∫₀^Δt expm(A_c s) ds B_c`` is
``[Δt³/6, Δt²/2, Δt] ⊗ I₂`` — no series truncation, no numerical integration.

Over one step the position is the cubic p(τ) = p + vτ + aτ²/2 + jτ³/6, τ ∈ [0, Δt], whose
Bernstein (Bézier) control points :func:`position_control_points` bound it: the curve
lies in their convex hull. The velocity is a quadratic with control points
:func:`velocity_control_points`; the acceleration is linear in τ.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "INPUT_SIZE",
    "STATE_SIZE",
    "continuous_matrices",
    "discretize",
    "position_control_points",
    "sample_piece",
    "step",
    "velocity_control_points",
]

STATE_SIZE = 6
INPUT_SIZE = 2


def continuous_matrices() -> tuple[np.ndarray, np.ndarray]:
    """(A_c (6, 6), B_c (6, 2)) of ẋ = A_c x + B_c j in the interleaved layout."""
    eye = np.eye(2)
    A = np.zeros((6, 6))
    A[0:2, 2:4] = eye
    A[2:4, 4:6] = eye
    B = np.zeros((6, 2))
    B[4:6] = eye
    return A, B


def discretize(dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact zero-order-hold matrices (A (6, 6), B (6, 2)) for step ``dt`` [s]:
    x⁺ = A x + B j."""
    eye = np.eye(2)
    A = np.eye(6)
    A[0:2, 2:4] = dt * eye
    A[0:2, 4:6] = 0.5 * dt * dt * eye
    A[2:4, 4:6] = dt * eye
    B = np.vstack([dt**3 / 6.0 * eye, 0.5 * dt * dt * eye, dt * eye])
    return A, B


def step(state: np.ndarray, jerk: np.ndarray, dt: float) -> np.ndarray:
    """Next state(s): ``state`` (..., 6) after holding ``jerk`` (..., 2) for ``dt`` [s]."""
    p, v, a = state[..., 0:2], state[..., 2:4], state[..., 4:6]
    p1 = p + dt * v + (0.5 * dt * dt) * a + (dt**3 / 6.0) * jerk
    v1 = v + dt * a + (0.5 * dt * dt) * jerk
    a1 = a + dt * jerk
    return np.concatenate([p1, v1, a1], axis=-1)


def position_control_points(state: np.ndarray, jerk: np.ndarray, dt: float) -> np.ndarray:
    """(4, 2) Bézier control points b0..b3 of the position over one step.

    b0 = p, b1 = p + vΔt/3, b2 = p + 2vΔt/3 + aΔt²/6, b3 = p(Δt).
    """
    p, v, a = state[0:2], state[2:4], state[4:6]
    out = np.empty((4, 2))
    out[0] = p
    out[1] = p + v * (dt / 3.0)
    out[2] = p + v * (2.0 * dt / 3.0) + a * (dt * dt / 6.0)
    out[3] = p + dt * v + (0.5 * dt * dt) * a + (dt**3 / 6.0) * jerk
    return out


def velocity_control_points(state: np.ndarray, jerk: np.ndarray, dt: float) -> np.ndarray:
    """(3, 2) Bézier control points of the velocity over one step: v, v + aΔt/2, v(Δt)."""
    v, a = state[2:4], state[4:6]
    return np.stack([v, v + a * (0.5 * dt), v + dt * a + (0.5 * dt * dt) * jerk])


def sample_piece(state: np.ndarray, jerk: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """States (len(tau), 6) along one piece at times ``tau`` [s] after its start."""
    tau = np.asarray(tau, dtype=np.float64)[:, None]
    p, v, a = state[0:2], state[2:4], state[4:6]
    return np.hstack(
        [
            p + v * tau + a * tau**2 / 2 + jerk * tau**3 / 6,
            v + a * tau + jerk * tau**2 / 2,
            a + jerk * tau,
        ]
    )
