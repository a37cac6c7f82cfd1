"""Cells and centroids against an independent shapely construction (to 1e-9).

The oracle builds each cell as an intersection of large shapely half-plane polygons,
with the obstacle planes from scipy's QP of Eq. (11) — not from our closed form.
"""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from scenes import random_scene
from scipy.optimize import minimize

import encircle
from encircle.geometry import area_centroid

BIG = 1e3


def halfplane(normal, offset, around) -> shapely.Polygon:
    """{p : normal·p ≤ offset} as a large polygon, built around ``around``."""
    a = np.asarray(normal, float) / np.linalg.norm(normal)
    offset = offset / np.linalg.norm(normal)
    t = np.array([-a[1], a[0]])
    foot = around + (offset - a @ around) * a
    return shapely.Polygon([foot - BIG * t, foot + BIG * t, foot + BIG * t - BIG * a, foot - BIG * t - BIG * a])


def qp_plane(p, verts):
    """Eq. (11): min ‖a‖² s.t. (ψ_l − p)·a ≥ 1, by SLSQP; returns the unit normal and the tight offset."""
    d = verts - p
    res = minimize(
        lambda a: a @ a,
        d.mean(axis=0) / (d.mean(axis=0) @ d.mean(axis=0)),
        jac=lambda a: 2 * a,
        constraints=[{"type": "ineq", "fun": lambda a: d @ a - 1.0, "jac": lambda a: d}],
        method="SLSQP",
        options={"ftol": 1e-15, "maxiter": 500},
    )
    a = res.x / np.linalg.norm(res.x)
    return a, float(np.min(verts @ a))


def oracle_cells(P, e, obstacles, radii, r_e, world):
    half = np.abs(P - e).max(axis=0)
    E = shapely.box(*(e - half), *(e + half))
    cells = []
    for i, p in enumerate(P):
        cell = E
        for j, q in enumerate(P):
            if j != i:
                a = (q - p) / np.linalg.norm(q - p)
                cell = cell.intersection(halfplane(a, a @ p + (np.linalg.norm(q - p) - radii[i] - radii[j]) / 2, p))
        a = (e - p) / np.linalg.norm(e - p)
        cell = cell.intersection(halfplane(a, a @ (p + e) / 2, p))
        for verts in obstacles:
            a, b = qp_plane(p, verts)
            cell = cell.intersection(halfplane(a, b - radii[i], p))
        cells.append(cell)
    cell = shapely.box(*world)
    for q in P:
        a = (q - e) / np.linalg.norm(q - e)
        cell = cell.intersection(halfplane(a, a @ (q + e) / 2, e))
    for verts in obstacles:
        a, b = qp_plane(e, verts)
        cell = cell.intersection(halfplane(a, b - r_e, e))
    cells.append(cell)
    return cells


@pytest.mark.parametrize("seed", range(24))
def test_cells_match_shapely(seed):
    rng = np.random.default_rng(seed)
    origin = [(0.0, 0.0), (1e4, -1e4), (250.0, 40.0)][seed % 3]
    sc = random_scene(rng, int(rng.integers(3, 9)), int(rng.integers(0, 14)), origin=origin, side=10.0)
    P, e = sc.pursuers.positions, sc.evader.positions[0]
    world = sc.world.as_array()
    cells, centroids = encircle.oa_ecbvc_cells(
        P, e, sc.obstacles, pursuer_radius=sc.pursuers.radii, evader_radius=sc.evader.radii[0], world=world
    )
    expected = oracle_cells(P, e, sc.obstacles, sc.pursuers.radii, sc.evader.radii[0], world)
    assert len(cells) == len(P) + 1
    for i, (ours, theirs) in enumerate(zip(cells, expected)):
        if theirs.is_empty or theirs.area < 1e-12:
            assert len(ours) < 3 or area_centroid(ours)[0] < 1e-9
            continue
        poly = shapely.Polygon(ours)
        assert poly.is_valid
        # Counter-clockwise vertices.
        assert shapely.is_ccw(shapely.LinearRing(ours))
        assert abs(poly.area - theirs.area) <= 1e-9 * max(1.0, theirs.area), i
        assert poly.symmetric_difference(theirs).area <= 1e-9 * max(1.0, theirs.area), i
        np.testing.assert_allclose(centroids[i], np.array(theirs.centroid.coords[0]), rtol=0, atol=1e-9)


def test_fixed_box_half_and_scalar_radius():
    """box_half replaces Eq. (8); E then bounds every pursuer cell."""
    P = np.array([[-2.0, 0.0], [2.0, 0.0], [0.0, 2.5]])
    e = np.array([0.0, 0.5])
    cells, c = encircle.oa_ecbvc_cells(P, e, pursuer_radius=0.2, evader_radius=0.1, box_half=[1.0, 1.0])
    for cell in cells:
        assert np.all(cell >= np.array([-1.0, -0.5]) - 1e-12) and np.all(cell <= np.array([1.0, 1.5]) + 1e-12)
    # With no world box the evader's cell is bounded by E (Eq. 12).
    assert shapely.box(-1.0, -0.5, 1.0, 1.5).buffer(1e-12).contains(shapely.Polygon(cells[3]))
    # A small E lies wholly on the evader's side of pursuer 0's bisector: empty cell, no centroid.
    cells, c = encircle.oa_ecbvc_cells(P, e, pursuer_radius=0.2, box_half=[0.3, 0.3])
    assert len(cells[0]) == 0 and np.all(np.isnan(c[0]))
    assert len(cells[3]) >= 3 and np.all(np.isfinite(c[3]))


def test_zero_area_cells_report_what_the_docstring_says():
    """E of zero width: pursuer 0 sits on it (a segment cell), the others are off it (empty)."""
    P = np.array([[0.0, 0.6], [2.0, -0.7], [-1.5, -0.4]])
    e = np.array([0.0, 0.0])
    cells, c = encircle.oa_ecbvc_cells(P, e, box_half=[0.0, 1.0])
    # Zero-area V_0: the fallback goal, the point of S_0 nearest the evader, here the foot
    # (0, 0.3) of the bisector with the evader on the segment; not the vertex mean.
    assert len(cells[0]) > 0 and area_centroid(cells[0])[0] == 0.0
    np.testing.assert_allclose(c[0], [0.0, 0.3], atol=1e-12)
    assert abs(c[0][1] - cells[0].mean(axis=0)[1]) > 0.1
    # Empty V_1, V_2: NaN.
    assert len(cells[1]) == len(cells[2]) == 0 and np.all(np.isnan(c[1:3]))
    # The evader's zero-area cell: the vertex mean.
    assert len(cells[3]) > 0 and area_centroid(cells[3])[0] == 0.0
    np.testing.assert_allclose(c[3], cells[3].mean(axis=0), atol=1e-12)
