"""Wilson intervals and the paired bootstrap ratio against hand values and scipy."""

import math

import numpy as np
import pytest
from scipy.stats import binomtest

from encircle.experiments.stats import paired_ratio, wilson_interval


@pytest.mark.parametrize(
    "k, n, lo, hi",
    [
        # z = 1.959964: 0/10 → (0, z²/(n+z²)); 10/10 → (n/(n+z²), 1); 5/10 by the formula.
        (0, 10, 0.0, 3.841459 / 13.841459),
        (10, 10, 10 / 13.841459, 1.0),
        (5, 10, 0.236593, 0.763407),
        (1, 1, 1 / 4.841459, 1.0),
    ],
)
def test_wilson_hand_values(k, n, lo, hi):
    got = wilson_interval(k, n)
    assert got == pytest.approx((lo, hi), abs=2e-6)


@pytest.mark.parametrize("k, n", [(0, 10), (5, 10), (10, 10), (3, 40), (87, 100), (1, 1), (999, 1000)])
def test_wilson_matches_scipy(k, n):
    ci = binomtest(k, n).proportion_ci(confidence_level=0.95, method="wilson")
    assert wilson_interval(k, n) == pytest.approx((ci.low, ci.high), abs=1e-12)


def test_wilson_rejects_impossible_counts_and_handles_none():
    with pytest.raises(ValueError):
        wilson_interval(11, 10)
    assert all(math.isnan(x) for x in wilson_interval(0, 0))


def test_paired_ratio_of_a_constant_factor_is_exact():
    a = np.array([10.0, 13.0, 21.5, 8.0, 30.0])
    r = paired_ratio(a, 1.25 * a)
    assert (r.ratio, r.n) == (pytest.approx(1.25), 5)
    assert r.lo == pytest.approx(1.25) and r.hi == pytest.approx(1.25)


def test_paired_ratio_is_reproducible_and_brackets_the_estimate():
    rng = np.random.default_rng(0)
    a = rng.uniform(10, 30, 60)
    b = a * rng.uniform(1.0, 1.6, 60)
    r1, r2 = paired_ratio(a, b), paired_ratio(a, b)
    assert r1 == r2
    assert r1.ratio == pytest.approx(b.sum() / a.sum())
    assert 1.0 < r1.lo < r1.ratio < r1.hi < 1.6
    # The percentile interval from an independent bootstrap of the same data agrees to
    # the Monte-Carlo error.
    idx = np.random.default_rng(123).integers(0, 60, size=(20000, 60))
    ref = np.percentile(b[idx].sum(1) / a[idx].sum(1), [2.5, 97.5])
    assert (r1.lo, r1.hi) == pytest.approx(tuple(ref), abs=0.01)


def test_paired_ratio_pairs_samples():
    # Pairing matters: shuffling the pairs widens the interval.
    rng = np.random.default_rng(1)
    a = rng.uniform(5, 50, 40)
    b = 1.1 * a + rng.normal(0, 0.5, 40)
    paired = paired_ratio(a, b)
    unpaired = paired_ratio(a, rng.permutation(b))
    assert paired.hi - paired.lo < 0.5 * (unpaired.hi - unpaired.lo)


def test_paired_ratio_empty_and_mismatched():
    r = paired_ratio([], [])
    assert r.n == 0 and math.isnan(r.ratio)
    assert r.to_dict() == {"ratio": None, "lo": None, "hi": None, "n": 0}
    with pytest.raises(ValueError):
        paired_ratio([1.0, 2.0], [1.0])
