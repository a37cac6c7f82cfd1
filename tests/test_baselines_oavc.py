"""OAVC: the cell against a shapely construction (the weighted centroid's quadrature is
tested in test_geometry_quadrature.py)."""

import numpy as np
import shapely
from shapely.geometry import Polygon, box
from shapely.ops import nearest_points

from encircle.geometry.obstacles import pack_obstacles
from encircle.geometry.quadrature import default_rule
from encircle.strategies.oavc import oavc_kernel


def test_oavc_cells_match_shapely_construction():
    rng = np.random.default_rng(5)
    world = np.array([0.0, 0.0, 20.0, 20.0])
    square = np.array([[9.0, 9.0], [11.0, 9.0], [11.0, 11.0], [9.0, 11.0]])
    obs = pack_obstacles([square])
    for _ in range(5):
        P = rng.uniform(1.0, 8.0, size=(4, 2))
        radii = np.full(4, 0.2)
        e = rng.uniform(12.0, 19.0, size=2)
        polygons, counts, goals = oavc_kernel(P, radii, e, world, 2.0, obs.packed, default_rule())
        for i in range(4):
            ref = box(*world)
            for j in range(4):
                if j == i:
                    continue
                a = (P[j] - P[i]) / np.linalg.norm(P[j] - P[i])
                b = a @ (P[i] + P[j]) / 2 - 0.2
                ref = ref.intersection(_halfplane(a, b))
            q = np.array(nearest_points(Polygon(square), shapely.points(P[i]))[0].coords[0])
            a = (q - P[i]) / np.linalg.norm(q - P[i])
            ref = ref.intersection(_halfplane(a, a @ q - 0.2))
            got = Polygon(polygons[i, :, : counts[i]].T)
            assert got.symmetric_difference(ref).area < 1e-9
            assert got.buffer(1e-9).contains(shapely.points(goals[i]))


def _halfplane(a, b, size=1e3):
    """The half-plane a·p ≤ b as a big shapely polygon."""
    t = np.array([-a[1], a[0]])
    base = a * b
    return Polygon([base + size * t, base - size * t, base - size * t - size * a, base + size * t - size * a])
