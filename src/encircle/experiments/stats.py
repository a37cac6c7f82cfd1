"""Statistics of trial sets: binomial intervals and paired bootstrap ratios (ALGORITHM.md §7).

Shared by ``encircle compare`` and the sweep reports; pure functions of arrays.

=====================================  ====================================================
:func:`wilson_interval`                Wilson score interval of a success rate k/n
:func:`paired_ratio`                   Σ b / Σ a over paired seeds, percentile bootstrap CI
:func:`kaplan_meier`                   capture-time survival with censored trials
:func:`km_quantile`                    a quantile (the median) of that distribution
=====================================  ====================================================
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = [
    "BOOTSTRAP_SEED",
    "Z95",
    "PairedRatio",
    "kaplan_meier",
    "km_quantile",
    "paired_ratio",
    "wilson_interval",
]

#: Φ⁻¹(0.975), the two-sided 95 % normal quantile.
Z95 = 1.959963984540054
#: The generator seed of every bootstrap, so reports are reproducible.
BOOTSTRAP_SEED = 20240


def wilson_interval(successes: int, trials: int, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval (lo, hi) of a binomial proportion (default 95 %).

    Returns (nan, nan) for zero trials.

    >>> [round(x, 4) for x in wilson_interval(5, 10)]
    [0.2366, 0.7634]
    """
    if trials < 0 or not 0 <= successes <= trials:
        raise ValueError(f"need 0 ≤ successes ≤ trials, got {successes}/{trials}")
    if trials == 0:
        return math.nan, math.nan
    n = float(trials)
    p = successes / n
    z2 = z * z
    centre = (p + z2 / (2 * n)) / (1 + z2 / n)
    half = z / (1 + z2 / n) * math.sqrt(p * (1 - p) / n + z2 / (4 * n * n))
    lo = 0.0 if successes == 0 else max(0.0, centre - half)
    hi = 1.0 if successes == trials else min(1.0, centre + half)
    return lo, hi


@dataclass(frozen=True)
class PairedRatio:
    """ratio = Σ b / Σ a over the n paired samples, with a (lo, hi) bootstrap interval."""

    ratio: float
    lo: float
    hi: float
    n: int

    def to_dict(self) -> dict:
        return {"ratio": _none(self.ratio), "lo": _none(self.lo), "hi": _none(self.hi), "n": self.n}


def _none(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


def paired_ratio(
    reference, other, *, resamples: int = 10_000, level: float = 0.95, seed: int = BOOTSTRAP_SEED
) -> PairedRatio:
    """Ratio of means of paired positive samples, ``mean(other) / mean(reference)``, with
    a percentile bootstrap interval over the pairs (pairs resampled together).

    reference, other : (n,) arrays of the same trials (e.g. t_c of two strategies on
    the seeds both captured). NaN ratio and interval for n = 0. ``seed`` fixes the
    resampling, so the same data always give the same interval.

    >>> paired_ratio([10.0, 20.0], [12.0, 24.0]).ratio
    1.2
    """
    a = np.asarray(reference, dtype=np.float64).ravel()
    b = np.asarray(other, dtype=np.float64).ravel()
    if a.shape != b.shape:
        raise ValueError(f"paired samples differ in length: {a.size} and {b.size}")
    n = a.size
    if n == 0:
        return PairedRatio(math.nan, math.nan, math.nan, 0)
    ratio = float(b.sum() / a.sum())
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, n, size=(resamples, n))
    boot = b[idx].sum(axis=1) / a[idx].sum(axis=1)
    tail = 50.0 * (1.0 - level)
    lo, hi = np.percentile(boot, [tail, 100.0 - tail])
    return PairedRatio(ratio, float(lo), float(hi), n)


def kaplan_meier(times, observed) -> tuple[np.ndarray, np.ndarray]:
    """Kaplan–Meier estimate of the survival S(t) = P(T > t) from right-censored samples.

    times : (n,) [s], the event time where ``observed``, else the censoring time (may be
    +inf: censored after every event); observed : (n,) bool. Returns ``(t, S)``, the
    distinct event times (k,) ascending and S just after each (k,): S(t) is S[j] on
    [t[j], t[j + 1]) and 1 before t[0]. A censoring time equal to an event time counts
    as still at risk at that time (the usual convention).

    >>> t, S = kaplan_meier([2.0, 3.0, 3.0, 5.0], [True, True, False, True])
    >>> t.tolist(), S.round(4).tolist()
    ([2.0, 3.0, 5.0], [0.75, 0.5, 0.0])
    """
    x = np.asarray(times, dtype=np.float64).ravel()
    d = np.asarray(observed, dtype=bool).ravel()
    if x.shape != d.shape:
        raise ValueError(f"times and observed differ in length: {x.size} and {d.size}")
    if np.any(np.isnan(x)) or np.any(np.isinf(x) & d):
        raise ValueError("event times must be finite; censoring times not NaN")
    t = np.unique(x[d])
    at_risk = x.size - np.searchsorted(np.sort(x), t, side="left")
    events = np.searchsorted(np.sort(x[d]), t, side="right") - np.searchsorted(np.sort(x[d]), t, side="left")
    S = np.cumprod(1.0 - events / at_risk) if t.size else np.zeros(0)
    return t, S


def km_quantile(times, observed, q: float = 0.5) -> float:
    """The q-quantile of the Kaplan–Meier distribution: the first event time where
    1 − S(t) ≥ q; NaN when fewer than a fraction q of the samples ever see the event
    (with censored trials counted, a median over captures alone would hide that).

    >>> km_quantile([2.0, 3.0, 3.0, 5.0], [True, True, False, True])
    3.0
    >>> km_quantile([2.0, 9.0, 9.0], [True, False, False])
    nan
    """
    t, survival = kaplan_meier(times, observed)
    hit = np.nonzero(survival <= 1.0 - q + 1e-12)[0]
    return float(t[hit[0]]) if hit.size else math.nan
