"""SH, AM and greedy against hand-computed cases; the projection into S_i against shapely."""

import math

import numpy as np
import pytest
import shapely
from shapely.geometry import Polygon, box
from shapely.ops import nearest_points

from encircle.core import observe
from encircle.geometry.obstacles import pack_obstacles
from encircle.strategies import Scene, make_strategy
from encircle.strategies.am import evader_voronoi_cell, shared_edges
from encircle.strategies.safety import safe_steps_kernel, step_toward
from encircle.strategies.sh import sh_velocities
from encircle.world.scenario import Box, Scenario, Team


def _scene(P, e, obstacles=(), world=(-20.0, -20.0, 20.0, 20.0), radius=0.15, speed=1.0, dt=0.1):
    P = np.asarray(P, dtype=float)
    sc = Scenario(
        name="hand",
        dt=dt,
        max_time=10.0,
        capture_radius=0.1,
        world=Box(*world),
        pursuers=Team(P, np.full(len(P), radius), speed),
        evader=Team(np.asarray(e, float)[None, :], np.array([radius]), 0.5),
        obstacles=tuple(np.asarray(o, float) for o in obstacles),
    )
    return Scene.from_scenario(sc)


def _plan(name, P, e, params=None, **kw):
    scene = _scene(P, e, **kw)
    s = make_strategy(name, "pursuer", params)
    s.reset(scene, np.random.default_rng(0))
    P = np.asarray(P, float)
    return s.plan(observe(0.0, 0, P, np.asarray(e, float)))


# ---- SH -------------------------------------------------------------------------------


@pytest.mark.parametrize("n", [2, 3, 4, 7])
def test_sh_symmetric_ring_heads_straight_at_the_evader(n):
    e = np.array([3.0, -2.0])
    ang = 0.4 + 2 * math.pi * np.arange(n) / n
    P = e + 5.0 * np.column_stack([np.cos(ang), np.sin(ang)])
    v, beta = sh_velocities(P, e, 1.0)
    np.testing.assert_allclose(beta, 0.0, atol=1e-12)
    np.testing.assert_allclose(v, (e - P) / 5.0, atol=1e-12)
    plan = _plan("sh", P, e)
    np.testing.assert_allclose(plan.goals, P + 0.1 * (e - P) / 5.0, atol=1e-12)


def test_sh_three_pursuers_by_hand():
    # Pursuers at angles 0, π/2, π and equal range 2 about the evader at the origin.
    P = np.array([[2.0, 0.0], [0.0, 2.0], [-2.0, 0.0]])
    v, beta = sh_velocities(P, np.zeros(2), 1.0)
    # Gaps (g⁺, g⁻): (π/2, π), (π/2, π/2), (π, π/2); Δ = (−π/2, 0, π/2).
    # C = sin(π (1/3)^(ln2/ln3)) = sin(π/2) = 1, S = |Δ|/(4π) = 1/8.
    b = math.pi / 2 * (1 - math.exp(-1 / 8))
    np.testing.assert_allclose(beta, [b, 0.0, b], atol=1e-12)
    # Pursuer 0 turns clockwise (toward the big gap below), pursuer 2 counter-clockwise.
    np.testing.assert_allclose(v[0], [-math.cos(b), -math.sin(b)], atol=1e-12)
    np.testing.assert_allclose(v[1], [0.0, -1.0], atol=1e-12)
    np.testing.assert_allclose(v[2], [math.cos(b), -math.sin(b)], atol=1e-12)
    np.testing.assert_allclose(np.hypot(*v.T), 1.0)


def test_sh_distance_factor_by_hand():
    # Two pursuers at angles 0 and π/2, ranges 1 and 3: n = 2 so the exponent is 1,
    # C = sin(π ρ/Σρ) = sin(π/4), sin(3π/4); Δ = ∓π (gaps 3π/2 and π/2).
    P = np.array([[1.0, 0.0], [0.0, 3.0]])
    _, beta = sh_velocities(P, np.zeros(2), 1.0)
    c = math.sin(math.pi / 4)
    expected = math.pi / 2 * (1 - math.exp(-0.25 * c))
    np.testing.assert_allclose(beta, [expected, expected], atol=1e-12)


def test_sh_single_pursuer_and_coincident_angles():
    v, beta = sh_velocities(np.array([[0.0, 4.0]]), np.zeros(2), 2.0)
    np.testing.assert_allclose(v, [[0.0, -2.0]])
    # Two pursuers on one ray: gaps 0 and 2π, so they split in opposite senses.
    v, beta = sh_velocities(np.array([[1.0, 0.0], [2.0, 0.0]]), np.zeros(2), 1.0)
    assert np.all(beta > 0) and np.sign(v[0, 1]) == -np.sign(v[1, 1])


# ---- AM -------------------------------------------------------------------------------


def test_am_evader_cell_and_edge_midpoints_by_hand():
    e = np.zeros(2)
    # The evader's cell is x ∈ [−1, 1], y ∈ [−1, 1.5]; the pursuer at (5, 0) is hidden
    # behind the one at (2, 0) (its bisector x = 2.5 misses the cell).
    P = np.array([[2.0, 0.0], [0.0, 3.0], [-2.0, 0.0], [0.0, -2.0], [5.0, 0.0]])
    cell = evader_voronoi_cell(P, e, np.array([-10.0, -10.0, 10.0, 10.0]))
    assert Polygon(cell).symmetric_difference(box(-1, -1, 1, 1.5)).area < 1e-12
    shares, mids = shared_edges(P, e, cell)
    assert shares.tolist() == [True, True, True, True, False]
    np.testing.assert_allclose(mids[:4], [[1.0, 0.25], [0.0, 1.5], [-1.0, 0.25], [0.0, -1.0]], atol=1e-12)
    plan = _plan("am", P, e)
    # Full speed (0.1 m per step) toward the midpoint; the hidden one straight at e.
    for i, target in enumerate([[1.0, 0.25], [0.0, 1.5], [-1.0, 0.25], [0.0, -1.0], [0.0, 0.0]]):
        d = np.asarray(target) - P[i]
        np.testing.assert_allclose(plan.goals[i], P[i] + 0.1 * d / np.linalg.norm(d), atol=1e-12)


def test_am_edge_against_the_world_box():
    # One pursuer: the evader's cell is the half of the world box nearer the evader.
    e = np.array([0.0, 0.0])
    P = np.array([[4.0, 0.0]])
    cell = evader_voronoi_cell(P, e, np.array([-10.0, -3.0, 10.0, 5.0]))
    shares, mids = shared_edges(P, e, cell)
    assert shares[0]
    np.testing.assert_allclose(mids[0], [2.0, 1.0], atol=1e-12)


# ---- greedy and the projection ---------------------------------------------------------


def test_greedy_heads_straight_at_the_evader():
    P = np.array([[0.0, 0.0], [3.0, 4.0]])
    e = np.array([6.0, 8.0])
    plan = _plan("greedy", P, e)
    np.testing.assert_allclose(plan.goals, [[0.06, 0.08], [3.06, 4.08]], atol=1e-12)


def test_greedy_step_is_stopped_by_the_buffered_obstacle_line():
    # Obstacle face at x = 0.5; the pursuer (r = 0.15) at x = 0.3 may reach x = 0.35.
    square = [[0.5, -1.0], [1.5, -1.0], [1.5, 1.0], [0.5, 1.0]]
    P = np.array([[0.3, 0.0]])
    e = np.array([5.0, 0.0])
    safe = _plan("greedy", P, e, obstacles=[square])
    np.testing.assert_allclose(safe.goals, [[0.35, 0.0]], atol=1e-12)
    raw = _plan("greedy", P, e, params={"safe": False}, obstacles=[square])
    np.testing.assert_allclose(raw.goals, [[0.4, 0.0]], atol=1e-12)
    # A slanted approach slides along the line instead of stopping.
    P = np.array([[0.3, -0.5]])
    e = np.array([5.3, 4.5])  # heading 45°
    slide = _plan("greedy", P, e, obstacles=[square])
    np.testing.assert_allclose(slide.goals[0], [0.35, -0.5 + 0.1 / math.sqrt(2)], atol=1e-12)


def _halfplane(a, b, size=1e3):
    t = np.array([-a[1], a[0]])
    base = a * b
    return Polygon([base + size * t, base - size * t, base - size * t - size * a, base + size * t - size * a])


def test_safe_set_and_projection_match_shapely():
    rng = np.random.default_rng(11)
    obstacles = [np.array([[2.0, 2.0], [3.0, 2.2], [2.6, 3.1]]), np.array([[-1.0, 1.0], [0.0, 1.0], [0.0, 2.0], [-1.0, 2.0]])]
    obs = pack_obstacles(obstacles)
    reach = 0.6
    checked = 0
    for trial in range(40):
        P = rng.uniform(-2.0, 4.0, size=(5, 2))
        radii = rng.uniform(0.05, 0.2, size=5)
        e = rng.uniform(-2.0, 4.0, size=2)
        free = all(shapely.distance(Polygon(o), shapely.points(p)) > r for o in obstacles for p, r in zip(P, radii))
        d = np.hypot(*(P[:, None] - P[None]).transpose(2, 0, 1)) - radii[:, None] - radii[None]
        np.fill_diagonal(d, 1.0)
        if not free or d.min() <= 0:
            continue
        desired = P + rng.normal(0.0, 0.5, size=(5, 2))
        polygons, counts, goals = safe_steps_kernel(P, radii, e, reach, desired, obs.packed)
        for i in range(5):
            ref = box(*(P[i] - reach), *(P[i] + reach))
            for j in range(5):
                if j != i:
                    a = (P[j] - P[i]) / np.linalg.norm(P[j] - P[i])
                    ref = ref.intersection(_halfplane(a, a @ P[i] + (np.linalg.norm(P[j] - P[i]) - radii[i] - radii[j]) / 2))
            a = (e - P[i]) / np.linalg.norm(e - P[i])
            ref = ref.intersection(_halfplane(a, a @ (P[i] + e) / 2))
            for o in obstacles:
                q = np.array(nearest_points(Polygon(o), shapely.points(P[i]))[0].coords[0])
                a = (q - P[i]) / np.linalg.norm(q - P[i])
                ref = ref.intersection(_halfplane(a, a @ q - radii[i]))
            got = Polygon(polygons[i, :, : counts[i]].T)
            assert got.symmetric_difference(ref).area < 1e-9
            want = np.array(nearest_points(ref, shapely.points(desired[i]))[0].coords[0])
            np.testing.assert_allclose(goals[i], want, atol=1e-9)
            checked += 1
    assert checked >= 50


def test_step_toward():
    P = np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]])
    T = np.array([[3.0, 4.0], [1.0, 1.05], [2.0, 2.0]])
    np.testing.assert_allclose(step_toward(P, T, 0.5), [[0.3, 0.4], [1.0, 1.05], [2.0, 2.0]])
