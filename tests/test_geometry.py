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
from encircle.geometry._kernels import (
    INSIDE_TOLERANCE,
    closest_pair,
    closest_point_segment,
    farthest_vertex_distance,
    point_in_polygon,
    point_segment_distance,
    point_triangle_distance,
)
from encircle.geometry._kernels import clip_halfplane as clip_rows
from encircle.geometry.obstacles import nearest_obstacle_distance, obstacle_count, pack_obstacles, unpack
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


@settings(max_examples=300, deadline=None, derandomize=True)
@given(coords, coords, coords, coords, coords, coords, offsets, st.booleans())
def test_point_segment_distance_matches_shapely(px, py, ax, ay, bx, by, shift, degenerate):
    p, a, b = np.array([px + shift, py]), np.array([ax + shift, ay]), np.array([bx + shift, by])
    if degenerate:
        b = a.copy()
    # GEOS has no distance to a segment shorter than ~1e-160 m; within 1e-9 m it is the point a.
    ref = shapely.Point(a) if np.hypot(*(b - a)) < 1e-9 else shapely.LineString([a, b])
    d = point_segment_distance(*p, *a, *b)
    assert d == pytest.approx(ref.distance(shapely.Point(p)), abs=1e-9)
    qx, qy, d2 = closest_point_segment(*p, *a, *b)
    assert ref.distance(shapely.Point(qx, qy)) < 1e-9  # q is on the segment ...
    assert math.sqrt(d2) == pytest.approx(d, abs=1e-9)  # ... and realises the distance


@settings(max_examples=300, deadline=None, derandomize=True)
@given(st.integers(0, 10**6), offsets, st.booleans())
def test_point_triangle_distance_matches_shapely(seed, shift, clockwise):
    rng = np.random.default_rng(seed)
    tri = rng.uniform(-3, 3, (3, 2)) + [shift, 0.0]
    ref = shapely.Polygon(tri)
    if ref.area < 1e-6:
        return
    if clockwise != (not shapely.is_ccw(ref.exterior)):
        tri = tri[::-1]
    for p in rng.uniform(-5, 5, (20, 2)) + [shift, 0.0]:
        d = point_triangle_distance(*p, *tri.ravel())
        assert d == pytest.approx(ref.distance(shapely.Point(p)), abs=1e-9)


def _ring(points: np.ndarray) -> np.ndarray:
    """Vertices in order of the convex hull of the points (a point, a segment or a polygon)."""
    h = shapely.MultiPoint(points).convex_hull
    return np.array(h.exterior.coords)[:-1] if h.geom_type == "Polygon" else np.array(h.coords)


@settings(max_examples=200, deadline=None, derandomize=True)
@given(st.integers(0, 10**6), st.integers(1, 6), st.integers(1, 6), offsets)
def test_closest_pair_points_lie_on_both_sets(seed, na, nb, shift):
    """Points, segments and polygons, near and far from the origin: the pair is on the two
    sets and as far apart as shapely's shortest line."""
    rng = np.random.default_rng(seed)
    a = _ring(rng.normal(size=(na, 2)) + [shift, 0.0])
    b = _ring(rng.normal(size=(nb, 2)) + [shift + rng.uniform(2.5, 6.0), rng.uniform(-3, 3)])
    ha, hb = shapely.MultiPoint(a).convex_hull, shapely.MultiPoint(b).convex_hull
    if ha.distance(hb) < 1e-6:
        return  # the kernel needs disjoint sets
    cax, cay, cbx, cby, d = closest_pair(a[:, 0].copy(), a[:, 1].copy(), len(a), b[:, 0].copy(), b[:, 1].copy(), len(b))
    assert d == pytest.approx(shapely.shortest_line(ha, hb).length, abs=1e-9)
    assert ha.distance(shapely.Point(cax, cay)) < 1e-9 and hb.distance(shapely.Point(cbx, cby)) < 1e-9
    assert math.hypot(cbx - cax, cby - cay) == pytest.approx(d, abs=1e-12)


def _rows(poly: np.ndarray, capacity: int) -> np.ndarray:
    out = np.zeros((2, capacity))
    out[:, : len(poly)] = poly.T
    return out


@settings(max_examples=300, deadline=None, derandomize=True)
@given(st.integers(0, 10**6), coords, coords, offsets)
def test_point_in_polygon_matches_shapely(seed, cx, cy, shift):
    rng = np.random.default_rng(seed)
    centre = np.array([cx + shift, cy])
    poly = _poly(seed, centre, 0.5 + seed % 4)
    ref = shapely.Polygon(poly)
    rows = _rows(poly, len(poly) + 2)
    origin = poly[0]
    for p in centre + rng.uniform(-6, 6, (40, 2)):
        if ref.exterior.distance(shapely.Point(p)) < 1e-9:
            continue  # the tolerance band: tested below
        assert point_in_polygon(rows, len(poly), p[0], p[1], origin) == ref.contains(shapely.Point(p))
    # Vertices count as inside (and edge midpoints, where they are representable to 1e-12 m);
    # a point 1e-9 m outside an edge does not.
    for i in range(len(poly)):
        a, b = poly[i], poly[(i + 1) % len(poly)]
        mid = 0.5 * (a + b)
        out = np.array([b[1] - a[1], a[0] - b[0]]) / np.hypot(*(b - a))  # outward normal (CCW)
        assert point_in_polygon(rows, len(poly), *a, origin)
        if shift == 0.0:
            assert point_in_polygon(rows, len(poly), *mid, origin)
        assert not point_in_polygon(rows, len(poly), *(mid + 1e-9 * out), origin)
    assert not point_in_polygon(rows, 2, *centre, origin)  # fewer than 3 vertices: nothing inside


def test_point_in_polygon_tolerance_scales_with_edge_length():
    square = _rows(np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]]), 4)
    o = np.zeros(2)
    # cross = edge length × distance outside, so the band is INSIDE_TOLERANCE m wide.
    assert point_in_polygon(square, 4, 5.0, -0.5 * INSIDE_TOLERANCE, o)
    assert not point_in_polygon(square, 4, 5.0, -2.0 * INSIDE_TOLERANCE, o)


@settings(max_examples=200, deadline=None, derandomize=True)
@given(st.integers(0, 10**6), st.floats(0, 2 * math.pi), st.floats(-1.5, 1.5))
def test_clip_rows_ping_pong_equals_separate_buffers(seed, angle, offset):
    """The row clipper gives the same polygon reading and writing rows of one work array
    as between two arrays, and farthest_vertex_distance is the largest vertex norm."""
    poly = _poly(seed, np.zeros(2), 1.0 + seed % 3)
    k = len(poly)
    a = np.array([math.cos(angle), math.sin(angle)])
    W = np.full((4, k + 1), np.nan)
    W[0:2, :k] = poly.T
    m = clip_rows(W, 0, k, a[0], a[1], offset, W, 2)
    out = np.full((2, k + 1), np.nan)
    assert clip_rows(_rows(poly, k), 0, k, a[0], a[1], offset, out, 0) == m
    if m > 0:
        np.testing.assert_array_equal(W[2:4, :m], out[:, :m])
        np.testing.assert_array_equal(W[0:2, :k], poly.T)  # the source rows are untouched
        assert farthest_vertex_distance(W, 2, m) == pytest.approx(np.hypot(*W[2:4, :m]).max(), rel=1e-15)
    assert farthest_vertex_distance(W, 0, 0) == 0.0


@pytest.mark.parametrize("m", [0, 1, 7, 40])
def test_packed_obstacles_unpack_to_the_set_arrays(m):
    rng = np.random.default_rng(m)
    polys = [_poly(int(rng.integers(10**6)), rng.uniform(-50, 50, 2) + 1e4, rng.uniform(0.3, 2.0)) for _ in range(m)]
    obs = pack_obstacles(polys)
    assert obs.packed.dtype == np.int64 and obs.packed.ndim == 1 and obs.packed.flags.c_contiguous
    assert obstacle_count(obs.packed) == m == obs.count
    parts = unpack(obs.packed)
    np.testing.assert_array_equal(parts.vx, obs.vx)
    np.testing.assert_array_equal(parts.vy, obs.vy)
    np.testing.assert_array_equal(parts.centre_x, obs.centres[:, 0])
    np.testing.assert_array_equal(parts.centre_y, obs.centres[:, 1])
    np.testing.assert_array_equal(parts.radii, obs.radii)
    np.testing.assert_array_equal(parts.grid_meta, obs.grid_meta)
    np.testing.assert_array_equal(parts.offsets, obs.offsets)
    np.testing.assert_array_equal(parts.grid_start, obs.grid_start)
    np.testing.assert_array_equal(parts.grid_items, obs.grid_items)
    for p in rng.uniform(-60, 60, (30, 2)) + 1e4:
        d = nearest_obstacle_distance(obs.packed, p[0], p[1])
        if m == 0:
            assert d == math.inf
            continue
        pt = shapely.Point(p)
        ref = min(shapely.Polygon(q).distance(pt) or -shapely.Polygon(q).exterior.distance(pt) for q in polys)
        assert d == pytest.approx(ref, abs=1e-9)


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
