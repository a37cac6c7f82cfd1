"""Geometry kernels against shapely, including slivers far from the origin."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

from encircle.geometry import (
    area_centroid,
    as_convex_polygon,
    clip_halfplane,
    closest_point,
    convex_hull,
    encirclement_distance,
    in_hull,
    signed_distance,
)
from encircle.geometry._kernels import closest_pair
from encircle.world.builtin import random_convex_polygon

coords = st.floats(-50, 50, allow_nan=False)
offsets = st.sampled_from([0.0, 1e4, -3e5])


def _poly(seed, centre, radius=1.0):
    return random_convex_polygon(np.random.default_rng(seed), centre, radius)


@settings(max_examples=300, deadline=None, derandomize=True)
@given(st.integers(0, 10**6), coords, coords, st.floats(0, 2 * math.pi), st.floats(-1.5, 1.5), offsets)
def test_clip_matches_shapely(seed, cx, cy, angle, offset, shift):
    centre = np.array([cx + shift, cy - shift])
    poly = _poly(seed, centre, 1.0 + seed % 3)
    normal = np.array([math.cos(angle), math.sin(angle)])
    b = float(normal @ centre + offset)
    ours = clip_halfplane(poly, normal, b)
    t = np.array([-normal[1], normal[0]])
    foot = centre + (b - normal @ centre) * normal
    big = 100.0
    hp = shapely.Polygon([foot - big * t, foot + big * t, foot + big * t - big * normal, foot - big * t - big * normal])
    theirs = shapely.Polygon(poly).intersection(hp)
    if theirs.area < 1e-12:
        assert len(ours) < 3 or area_centroid(ours)[0] < 1e-9
        return
    assert abs(shapely.Polygon(ours).area - theirs.area) < 1e-9 * max(1, theirs.area)
    assert shapely.Polygon(ours).symmetric_difference(theirs).area < 1e-9


@settings(max_examples=200, deadline=None, derandomize=True)
@given(st.integers(0, 10**6), offsets, st.floats(1e-7, 1e-2))
def test_sliver_centroid_far_from_origin_is_inside(seed, shift, width):
    """A thin sliver at 1e4 m: the centroid stays inside and matches shapely's."""
    rng = np.random.default_rng(seed)
    base = np.array([shift, -shift]) + rng.uniform(-10, 10, 2)
    length = rng.uniform(0.1, 3.0)
    ang = rng.uniform(0, 2 * math.pi)
    u = np.array([math.cos(ang), math.sin(ang)])
    n = np.array([-u[1], u[0]])
    sliver = np.array([base, base + length * u, base + length * u + width * n, base + 0.3 * length * u + width * n])
    area, c = area_centroid(sliver)
    ref = shapely.Polygon(sliver)
    assert area == pytest.approx(ref.area, rel=1e-6, abs=1e-15)
    # Inside: its offset across the sliver lies in [0, width] (to round-off).
    across = (c - base) @ n
    along = (c - base) @ u
    assert -1e-9 <= across <= width + 1e-9
    assert 0 <= along <= length
    np.testing.assert_allclose(c, np.array(ref.centroid.coords[0]), atol=1e-9)


@settings(max_examples=300, deadline=None, derandomize=True)
@given(st.integers(0, 10**6), coords, coords, coords, coords, offsets)
def test_closest_point_and_signed_distance(seed, cx, cy, px, py, shift):
    centre = np.array([cx + shift, cy])
    poly = _poly(seed, centre, 2.0)
    p = np.array([px + shift, py]) * 0.1 + centre * 0.9
    ref = shapely.Polygon(poly)
    pt = shapely.Point(p)
    d = signed_distance(poly, p)
    if ref.contains(pt):
        assert d <= 0
        assert -d == pytest.approx(ref.exterior.distance(pt), abs=1e-9)
        np.testing.assert_allclose(closest_point(poly, p), p)
    else:
        assert d == pytest.approx(ref.distance(pt), abs=1e-9)
        q = closest_point(poly, p)
        assert ref.exterior.distance(shapely.Point(q)) < 1e-9
        assert np.hypot(*(q - p)) == pytest.approx(d, abs=1e-9)


@settings(max_examples=300, deadline=None, derandomize=True)
@given(st.integers(0, 10**6), st.integers(1, 12), offsets)
def test_hull_and_encirclement_distance(seed, n, shift):
    rng = np.random.default_rng(seed)
    P = rng.uniform(-5, 5, (n, 2)) + [shift, 0.0]
    e = rng.uniform(-5, 5, 2) + [shift, 0.0]
    hull = shapely.MultiPoint(P).convex_hull
    idx = convex_hull(P)
    d = encirclement_distance(P, e)
    if hull.geom_type == "Polygon":
        assert shapely.Polygon(P[idx]).symmetric_difference(hull).area < 1e-9
        pt = shapely.Point(e)
        if hull.contains(pt):
            assert d < 0 and in_hull(P, e)
            assert -d == pytest.approx(hull.exterior.distance(pt), abs=1e-9)
        else:
            assert d >= 0 and not in_hull(P, e)
            assert d == pytest.approx(hull.distance(pt), abs=1e-9)
    else:
        # Fewer than 3 non-collinear pursuers: never encircled (§4).
        assert d >= 0 and not in_hull(P, e)
        assert d == pytest.approx(hull.distance(shapely.Point(e)), abs=1e-9)


def test_encirclement_distance_examples():
    tri = [[-1, -1], [1, -1], [0, 1]]
    assert encirclement_distance(tri, [0, 0]) == pytest.approx(-2 / math.sqrt(20))
    assert encirclement_distance(tri, [0, 3]) == pytest.approx(2.0)
    assert encirclement_distance(tri, [0, -1]) == 0.0 and not in_hull(tri, [0, -1])  # on the boundary


def test_closest_pair_matches_shapely():
    rng = np.random.default_rng(3)
    for _ in range(50):
        a = rng.normal(size=(int(rng.integers(1, 6)), 2))
        b = rng.normal(size=(int(rng.integers(1, 6)), 2)) + np.array([12.0, 0.0])
        ha = shapely.MultiPoint(a).convex_hull
        hb = shapely.MultiPoint(b).convex_hull

        def ring(h):
            if h.geom_type == "Polygon":
                return np.array(h.exterior.coords)[:-1]
            return np.array(h.coords)

        ra, rb = ring(ha), ring(hb)
        *_, d = closest_pair(ra[:, 0].copy(), ra[:, 1].copy(), len(ra), rb[:, 0].copy(), rb[:, 1].copy(), len(rb))
        assert abs(d - ha.distance(hb)) < 1e-12


class TestConvexPolygonValidation:
    def test_clockwise_is_reversed(self):
        cw = [[0, 0], [0, 1], [1, 1], [1, 0]]
        out = as_convex_polygon(cw)
        assert shapely.is_ccw(shapely.LinearRing(out))
        assert shapely.Polygon(out).equals(shapely.Polygon(cw))

    def test_repeated_and_closing_vertices_dropped(self):
        out = as_convex_polygon([[0, 0], [1, 0], [1, 0], [1, 1], [0, 1], [0, 0]])
        assert len(out) == 4

    @pytest.mark.parametrize(
        "verts, message",
        [
            ([[0, 0], [1, 0]], "at least 3 distinct"),
            ([[0, 0], [1, 0], [1, 0]], "at least 3 distinct"),
            ([[0, 0], [1, 0], [2, 0]], "zero area"),
            ([[0, 0], [2, 0], [1, 0.2], [2, 2], [0, 2]], "not convex"),
            ([[math.cos(a), math.sin(a)] for a in np.arange(5) * 4 * math.pi / 5], "self-intersecting"),
            ([[0, 0], [1, 1], [1, 0], [0, 1]], "self-intersecting"),
            ([[0, 0], [1, float("nan")], [0, 1]], "finite"),
        ],
    )
    def test_bad_polygons(self, verts, message):
        with pytest.raises(ValueError, match=message):
            as_convex_polygon(verts, "obstacles[3]")
        with pytest.raises(ValueError, match=r"obstacles\[3\]"):
            as_convex_polygon(verts, "obstacles[3]")
