"""Safety of the higher-order movers and of the inflated planners under noise, checked
independently of the planner: shapely distances from the recorded trajectory, and for
the triple integrator the continuous-time path between samples (the cubic pieces
rebuilt from the recorded p, v, a and the finite-difference jerk)."""

from __future__ import annotations

import math

import numpy as np
import shapely

from encircle import simulate
from encircle.control.triple import default_limits
from encircle.control.unicycle import DEFAULT_TURN_RATE
from encircle.dynamics import unicycle
from encircle.world.scenario import Box, Scenario, Team

RADIUS = 0.15
TOL = 1e-9
LIMIT_TOL = 1e-6
SAMPLES = np.linspace(0.0, 1.0, 21)[1:-1]


def _square(rng, c, half):
    a = rng.uniform(0, np.pi / 2)
    R = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    return (np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * half) @ R.T + c


def near_contact_scene(seed: int, n: int = 4, obstacles: int = 10, max_time: float = 2.0, clearance: float = 0.0) -> Scenario:
    """A 6 m × 6 m arena, dense small obstacles, pursuers started within 2 cm (beyond
    ``clearance``) of touching each other or an obstacle, the evader in the middle."""
    rng = np.random.default_rng(seed)
    while True:
        obs = [_square(rng, rng.uniform(0.5, 5.5, 2), rng.uniform(0.15, 0.4)) for _ in range(obstacles)]
        polys = [shapely.Polygon(o) for o in obs]
        union = shapely.union_all(polys)
        P = []
        for _ in range(200):
            if len(P) == n:
                break
            gap = clearance + rng.uniform(0.0, 0.02)
            if P and rng.random() < 0.6:  # touch a pursuer
                base = P[rng.integers(len(P))]
                ang = rng.uniform(0, 2 * np.pi)
                p = base + (2 * RADIUS + gap) * np.array([np.cos(ang), np.sin(ang)])
            else:  # touch an obstacle
                o = polys[rng.integers(len(polys))]
                q = np.array(o.exterior.interpolate(rng.uniform(0, o.exterior.length)).coords[0])
                out = q - np.array(o.centroid.coords[0])
                p = q + out / np.linalg.norm(out) * (RADIUS + gap + 1e-6)
            if not (0.3 < p[0] < 5.7 and 0.3 < p[1] < 5.7):
                continue
            if union.distance(shapely.Point(p)) < RADIUS + clearance:
                continue
            if any(np.hypot(*(p - q)) < 2 * (RADIUS + clearance) for q in P):
                continue
            P.append(p)
        if len(P) < n:
            continue
        P = np.array(P)
        e = P.mean(axis=0) + rng.normal(0, 0.3, 2)
        if union.distance(shapely.Point(e)) < RADIUS or np.min(np.hypot(*(P - e).T)) <= 0.35:
            continue
        if not (0.2 < e[0] < 5.8 and 0.2 < e[1] < 5.8):
            continue
        return Scenario(
            name=f"near-contact-{seed}",
            dt=0.1,
            max_time=max_time,
            capture_radius=0.35,
            world=Box(0.0, 0.0, 6.0, 6.0),
            pursuers=Team(P, np.full(n, RADIUS), 1.0),
            evader=Team(e[None, :], np.array([RADIUS]), 0.9),
            obstacles=tuple(obs),
        )


def _clearances(points: np.ndarray, sc: Scenario) -> tuple[float, float]:
    """(min over points of obstacle distance − r, min pairwise distance − 2r); points (T, n, 2)."""
    union = shapely.union_all([shapely.Polygon(o) for o in sc.obstacles])
    flat = points.reshape(-1, 2)
    d_o = shapely.distance(shapely.points(flat), union).min() - RADIUS
    iu, ju = np.triu_indices(points.shape[1], 1)
    if iu.size == 0:
        return float(d_o), math.inf
    d_p = np.hypot(*(points[:, iu] - points[:, ju]).transpose(2, 0, 1)).min() - 2 * RADIUS
    return float(d_o), float(d_p)


def _triple_pieces(P, V, A, dt):
    """Jerk per step from the recorded accelerations and the positions inside each step."""
    J = np.diff(A, axis=0) / dt  # (T, n, 2)
    tau = SAMPLES[:, None, None, None] * dt
    inner = P[None, :-1] + V[None, :-1] * tau + A[None, :-1] * tau**2 / 2 + J[None] * tau**3 / 6
    vel = V[None, :-1] + A[None, :-1] * tau + J[None] * tau**2 / 2
    return J, inner.reshape(-1, *P.shape[1:]), vel.reshape(-1, *P.shape[1:])


def test_triple_integrator_never_collides_in_continuous_time():
    worst_o = worst_p = math.inf
    fallbacks = 0
    for seed in range(300):
        sc = near_contact_scene(seed, max_time=1.5)
        r = simulate(sc, dynamics="triple", seed=seed)
        tr, m = r.trajectory, r.metrics
        dt = sc.dt
        P, V, A = tr.pursuers, tr.pursuer_velocities, tr.pursuer_accelerations
        a_max, j_max = default_limits(1.0)
        J, inner, vel = _triple_pieces(P, V, A, dt)
        # Finite differences agree with the recorded derivatives (exact cubic pieces).
        p_end = P[:-1] + V[:-1] * dt + A[:-1] * dt**2 / 2 + J * dt**3 / 6
        v_end = V[:-1] + A[:-1] * dt + J * dt**2 / 2
        assert np.abs(p_end - P[1:]).max() < 1e-9, seed
        assert np.abs(v_end - V[1:]).max() < 1e-9, seed
        # Limits, at the samples and between them.
        assert np.hypot(*vel.transpose(2, 0, 1)).max() <= 1.0 + LIMIT_TOL, seed
        assert np.hypot(*V.transpose(2, 0, 1)).max() <= 1.0 + LIMIT_TOL, seed
        assert np.hypot(*A.transpose(2, 0, 1)).max() <= a_max + LIMIT_TOL, seed
        assert np.hypot(*J.transpose(2, 0, 1)).max() <= j_max + LIMIT_TOL, seed
        d_o, d_p = _clearances(np.concatenate([P, inner]), sc)
        assert d_o >= -TOL and d_p >= -TOL, (seed, d_o, d_p)
        # The evader flies the same planner: clear of obstacles, between samples too.
        _, e_inner, _ = _triple_pieces(tr.evader[:, None], tr.evader_velocities[:, None], tr.evader_accelerations[:, None], dt)
        e_o, _ = _clearances(np.concatenate([tr.evader[:, None], e_inner]), sc)
        assert e_o >= -TOL, (seed, e_o)
        assert m.collisions == 0
        worst_o, worst_p = min(worst_o, d_o), min(worst_p, d_p)
        fallbacks += m.fallbacks
    # Near-contact starts: the margins really were tested.
    assert worst_o < 0.03 and worst_p < 0.03


def test_unicycle_never_collides_and_respects_its_limits():
    for seed in range(300):
        sc = near_contact_scene(1000 + seed, max_time=3.0)
        r = simulate(sc, dynamics="unicycle", seed=seed)
        tr = r.trajectory
        dt = sc.dt
        P, V, TH = tr.pursuers, tr.pursuer_velocities, tr.pursuer_headings
        speed = np.hypot(*V.transpose(2, 0, 1))
        assert speed.max() <= 1.0 + LIMIT_TOL
        dth = np.remainder(np.diff(TH, axis=0) + np.pi, 2 * np.pi) - np.pi
        assert np.abs(dth).max() <= DEFAULT_TURN_RATE * dt + LIMIT_TOL
        # Recorded velocity points along the recorded heading.
        moving = speed > 1e-9
        assert np.allclose(V[moving], speed[moving][:, None] * np.stack([np.cos(TH[moving]), np.sin(TH[moving])], -1), atol=1e-9)
        # The arc rebuilt from (θ_k, v_{k+1}, Δθ/Δt) ends at the next sample; sample it.
        inner = []
        for k in range(P.shape[0] - 1):
            for i in range(P.shape[1]):
                x, y, _ = unicycle.step(*P[k, i], TH[k, i], speed[k + 1, i], dth[k, i] / dt, dt)
                assert abs(x - P[k + 1, i, 0]) < 1e-9 and abs(y - P[k + 1, i, 1]) < 1e-9
            inner.append(
                [[unicycle.step(*P[k, i], TH[k, i], speed[k + 1, i], dth[k, i] / dt, s * dt)[:2] for i in range(P.shape[1])] for s in SAMPLES]
            )
        pts = np.concatenate([P, np.array(inner).reshape(-1, P.shape[1], 2)]) if inner else P
        d_o, d_p = _clearances(pts, sc)
        assert d_o >= -TOL and d_p >= -TOL, (seed, d_o, d_p)
        assert r.metrics.collisions == 0


def test_bounded_noise_with_inflated_radii_never_collides():
    """Triple integrators under bounded sensing noise (σ = 2 cm, |ε| ≤ 3 cm), a one-step
    delay, 10 % dropped updates and bounded actuation noise (≤ 5 mm per step), radii
    inflated by the declared 3.5 cm. Sensing error moves the goals only; actuation error
    moves the robots off their plans, which the inflation absorbs."""
    unc = {
        "position_noise": 0.02, "noise_bound": 0.03, "delay": 1, "drop_probability": 0.1,
        "actuation_noise": 0.003, "actuation_bound": 0.005, "error_bound": 0.035,
    }
    _never_collides_under(unc, "triple", first_scene=5000, max_time=1.5)


def test_single_integrator_under_bounded_noise_with_inflated_radii_never_collides():
    """Clamped single integrators that sense every position (their own too) with bounded
    noise (σ = 2 cm, |ε| ≤ 4 cm) and plan with radii inflated by the 4 cm bound: the robot
    commands its step from the sensed position, and a sensed position inside an inflated
    buffer has to move out (cells.ROUND_OFF), so the true clearance never drops below r."""
    unc = {"position_noise": 0.02, "noise_bound": 0.04, "error_bound": 0.04}
    _never_collides_under(unc, "single", first_scene=9000, max_time=2.0)


def _never_collides_under(unc: dict, dynamics: str, first_scene: int, max_time: float, scenes: int = 200) -> None:
    """Near-contact scenes (4 cm clearance) under ``unc``: true clearances never below the radii."""
    for seed in range(scenes):
        sc = near_contact_scene(first_scene + seed, max_time=max_time, clearance=0.04)
        r = simulate(sc, dynamics=dynamics, seed=seed, uncertainty=unc)
        d_o, d_p = _clearances(r.trajectory.pursuers, sc)
        assert d_o >= -TOL and d_p >= -TOL, (seed, d_o, d_p)
        assert r.metrics.collisions == 0
