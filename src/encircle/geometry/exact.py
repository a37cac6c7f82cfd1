"""Compiled replicas of two pieces of arithmetic the Python code relies on, bit for bit.

Compiled code that takes over a computation numpy or Python used to do (the batched
engine, :mod:`encircle.batch`, and the strategies' shared kernels) must give the same
bits, or trials that should be identical drift apart:

- :func:`numpy_sum` is ``numpy.add.reduce`` of a contiguous float64 vector: numpy sums
  in pairs of blocks (8 partial sums per block of at most 128, halves above), not left
  to right, and the result depends on that order in its last bits.
- :func:`python_hypot` is Python's :func:`math.hypot` of two floats (CPython's
  ``vector_norm``: exact squares and compensated sums, then one correction step), which
  differs from the C library's ``hypot`` (numpy's, and numba's ``math.hypot``) in the
  last bit for about one pair in 200. Subnormal magnitudes (below 1e-300) are outside
  what it replicates.

``tests/test_batch.py`` checks both against numpy and Python on many random inputs.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ._kernels import ZERO

__all__ = ["numpy_sum", "python_hypot"]

#: numpy's block size for pairwise summation (``PW_BLOCKSIZE``).
_BLOCK = 128


@njit(cache=True, error_model="numpy")
def _block(a, start, n):
    """numpy's sum of one block of at most 128 values: 8 partial sums, then the rest."""
    if n < 8:
        res = -0.0
        for i in range(start, start + n):
            res += a[i]
        return res
    r0 = a[start]
    r1 = a[start + 1]
    r2 = a[start + 2]
    r3 = a[start + 3]
    r4 = a[start + 4]
    r5 = a[start + 5]
    r6 = a[start + 6]
    r7 = a[start + 7]
    i = 8
    whole = n - n % 8
    while i < whole:
        j = start + i
        r0 += a[j]
        r1 += a[j + 1]
        r2 += a[j + 2]
        r3 += a[j + 3]
        r4 += a[j + 4]
        r5 += a[j + 5]
        r6 += a[j + 6]
        r7 += a[j + 7]
        i += 8
    res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        res += a[start + i]
        i += 1
    return res


@njit(cache=True, error_model="numpy")
def _pairwise(a, start, n):
    """numpy's pairwise sum of a[start:start + n]: blocks of ≤ 128, else the sum of the
    two halves (the first a multiple of 8). Evaluated with an explicit stack, not by
    recursion (a recursive compiled function cannot be loaded from numba's cache)."""
    if n <= _BLOCK:
        return _block(a, start, n)
    depth = 64  # the halves shrink geometrically: far more than any array needs
    f_start = np.empty(depth, dtype=np.int64)
    f_n = np.empty(depth, dtype=np.int64)
    f_half = np.empty(depth, dtype=np.int64)
    f_state = np.empty(depth, dtype=np.int64)  # 0 new, 1 awaiting the left half, 2 the right
    f_left = np.empty(depth)
    f_start[0] = start
    f_n[0] = n
    f_state[0] = 0
    top = 1
    result = 0.0
    while top > 0:
        f = top - 1
        m = f_n[f]
        if m <= _BLOCK or f_state[f] == 2:
            if m <= _BLOCK:
                value = _block(a, f_start[f], m)
            else:
                value = f_left[f] + result  # result holds the right half just delivered
            top -= 1
            if top > 0 and f_state[top - 1] == 1:
                f_left[top - 1] = value
                f_state[top - 1] = 2
                g = top - 1
                f_start[top] = f_start[g] + f_half[g]
                f_n[top] = f_n[g] - f_half[g]
                f_state[top] = 0
                top += 1
            else:
                result = value
        else:  # a new frame: descend into its left half
            half = m // 2
            half -= half % 8
            f_half[f] = half
            f_state[f] = 1
            f_start[top] = f_start[f]
            f_n[top] = half
            f_state[top] = 0
            top += 1
    return result


@njit(cache=True, error_model="numpy")
def numpy_sum(a, n):
    """``a[:n].sum()`` for a contiguous float64 vector ``a``, in numpy's order."""
    return 0.0 + _pairwise(a, ZERO, n)  # not a literal 0: one compilation of _block (ZERO)


@njit(cache=True, error_model="numpy")
def _exact_product(x, y):
    """x·y as hi + lo exactly (Dekker's split product)."""
    t = x * 134217729.0  # 2**27 + 1
    xh = t - (t - x)
    xl = x - xh
    t = y * 134217729.0
    yh = t - (t - y)
    yl = y - yh
    p = xh * yh
    q = xh * yl + xl * yh
    z = p + q
    return z, p - z + q + xl * yl


@njit(cache=True, error_model="numpy")
def python_hypot(x, y):
    """:func:`math.hypot` (x, y) of CPython ≥ 3.10, bit for bit (normal magnitudes)."""
    ax = abs(x)
    ay = abs(y)
    if math.isinf(ax) or math.isinf(ay):
        return math.inf
    if math.isnan(ax) or math.isnan(ay):
        return math.nan
    m = max(ax, ay)
    if m == 0.0:
        return m
    _, e = math.frexp(m)
    scale = math.ldexp(1.0, -e)
    csum = 1.0
    frac1 = 0.0
    frac2 = 0.0
    for v in (ax, ay):
        v *= scale
        hi, lo = _exact_product(v, v)
        s = csum + hi
        frac2 += (csum - s) + hi
        csum = s
        frac1 += lo
    h = math.sqrt(csum - 1.0 + (frac1 + frac2))
    hi, lo = _exact_product(-h, h)
    s = csum + hi
    frac2 += (csum - s) + hi
    csum = s
    frac1 += lo
    h += (csum - 1.0 + (frac1 + frac2)) / (2.0 * h)
    return h / scale
