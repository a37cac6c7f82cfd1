"""Gaussian-weighted centroids (geometry/quadrature.py): the triangle rule, and the
centroid against independent integrals (scipy's adaptive dblquad, a dense grid, shapely)."""

import math

import numpy as np
import pytest
import shapely
from scipy.integrate import dblquad
from shapely.geometry import Polygon

from encircle.geometry.quadrature import RULE_DEGREE, default_rule, gaussian_centroid, triangle_rule

PENTAGON = np.array([[0.0, 0.0], [6.0, -1.0], [8.0, 4.0], [3.0, 7.0], [-1.0, 3.0]])


def _centroid(poly, e, sigma):
    p = np.ascontiguousarray(poly, dtype=np.float64)
    cx, cy, ok = gaussian_centroid(p[:, 0].copy(), p[:, 1].copy(), len(p), float(e[0]), float(e[1]), sigma, default_rule())
    return np.array([cx, cy]), ok


def _dblquad_centroid(poly, e, sigma):
    """Adaptive scipy quadrature of the same density over a fan of the polygon."""

    def phi(x, y):
        return math.exp(-((x - e[0]) ** 2 + (y - e[1]) ** 2) / (2 * sigma * sigma))

    m = np.zeros(3)
    for t in range(1, len(poly) - 1):
        a, b, c = poly[0], poly[t], poly[t + 1]
        jac = abs((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]))
        for j, g in enumerate((lambda x, y: 1.0, lambda x, y: x, lambda x, y: y)):

            def f(v, u, g=g, a=a, b=b, c=c):
                x = a[0] + u * (b[0] - a[0]) + v * (c[0] - a[0])
                y = a[1] + u * (b[1] - a[1]) + v * (c[1] - a[1])
                return g(x, y) * phi(x, y)

            val, _ = dblquad(f, 0.0, 1.0, 0.0, lambda u: 1.0 - u, epsabs=0.0, epsrel=1e-11)
            m[j] += jac * val
    return m[1:] / m[0]


def test_rule_integrates_monomials_exactly():
    # ∫_T x^a y^b = a! b! / (a + b + 2)! on the reference triangle.
    rule = triangle_rule()
    assert RULE_DEGREE >= 10
    for a in range(RULE_DEGREE + 1):
        for b in range(RULE_DEGREE + 1 - a):
            got = float((rule[:, 2] * rule[:, 0] ** a * rule[:, 1] ** b).sum())
            exact = math.factorial(a) * math.factorial(b) / math.factorial(a + b + 2)
            assert got == pytest.approx(exact, rel=1e-12), (a, b)
    # ... and not one degree more (so the claimed degree is the real one).
    a = RULE_DEGREE + 1
    got = float((rule[:, 2] * rule[:, 0] ** a).sum())
    assert abs(got - math.factorial(a) / math.factorial(a + 2)) > 1e-15


@pytest.mark.parametrize(
    "evader, sigma",
    [((2.0, 2.0), 2.0), ((3.0, 3.0), 0.7), ((15.0, 15.0), 2.0), ((30.0, -5.0), 1.0), ((7.5, 3.9), 0.25)],
)
def test_weighted_centroid_matches_adaptive_quadrature(evader, sigma):
    got, ok = _centroid(PENTAGON, evader, sigma)
    assert ok
    np.testing.assert_allclose(got, _dblquad_centroid(PENTAGON, evader, sigma), atol=1e-6, rtol=0)
    assert Polygon(PENTAGON).buffer(1e-9).contains(shapely.points(got))


def test_weighted_centroid_matches_dense_grid():
    # A second, cruder oracle: midpoint rule on a 2000² grid clipped by shapely.
    e, sigma = np.array([5.0, 1.0]), 1.5
    x0, y0, x1, y1 = Polygon(PENTAGON).bounds
    n = 2000
    xs = x0 + (np.arange(n) + 0.5) * (x1 - x0) / n
    ys = y0 + (np.arange(n) + 0.5) * (y1 - y0) / n
    X, Y = np.meshgrid(xs, ys)
    w = np.exp(-((X - e[0]) ** 2 + (Y - e[1]) ** 2) / (2 * sigma**2)) * shapely.contains_xy(Polygon(PENTAGON), X, Y)
    grid = np.array([(w * X).sum(), (w * Y).sum()]) / w.sum()
    got, _ = _centroid(PENTAGON, e, sigma)
    np.testing.assert_allclose(got, grid, atol=5e-3)


def test_large_sigma_is_the_plain_centroid():
    for poly in (PENTAGON, PENTAGON * 3.0 + 1e3, np.array([[0.0, 0.0], [1e-3, 0.0], [0.0, 20.0]])):
        got, _ = _centroid(poly - poly[0], poly[0] + 2.0 - poly[0], 1e9)
        c = Polygon(poly).centroid
        np.testing.assert_allclose(got + poly[0], [c.x, c.y], atol=1e-9)


def test_far_cell_does_not_underflow():
    # φ is ~e^-5000 on the whole cell; the scaled density still has a centroid, pulled
    # to the edge facing the evader.
    got, ok = _centroid(PENTAGON, (300.0, 3.0), 1.0)
    assert ok and np.all(np.isfinite(got))
    assert got[0] > 7.0


def test_a_cell_much_larger_than_sigma_centres_on_the_evader():
    # The evader 10σ or more inside an 80 m cell: φ is symmetric about it up to e^-50.
    big = np.array([[0.0, 0.0], [60.0, -10.0], [80.0, 40.0], [30.0, 70.0], [-10.0, 30.0]])
    for e in ([20.0, 20.0], [45.0, 30.0], [25.0, 50.0]):
        got, ok = _centroid(big, e, 2.0)
        assert ok
        np.testing.assert_allclose(got, e, atol=1e-8)
