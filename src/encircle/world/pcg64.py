"""numpy's default generator, ``numpy.random.default_rng(seed)``, in compiled code.

``default_rng(seed)`` is PCG64 (O'Neill's 128-bit LCG with the XSL-RR output) seeded by
``SeedSequence(seed)``. :func:`seeded` builds the same state from an integer seed inside
compiled code, and :func:`uniform`, :func:`integers` draw what ``Generator.uniform(low,
high)`` and ``Generator.integers(low, high)`` draw, number for number — so the batch can
restart many trials in one compiled call without creating a Generator per trial
(tests/test_layouts.py checks the streams against numpy's).

A state is a uint64 array (6,): the LCG state (high, low words), its increment (high,
low), and numpy's buffered 32-bit half (a flag and the word) that bounded integers use.
:func:`uniform` and :func:`integers` also take a ``numpy.random.Generator`` (they then
call its methods), so one sampler serves both.
"""

from __future__ import annotations

import numpy as np
from numba import njit, types
from numba.extending import overload

__all__ = ["integers", "seeded", "uniform"]

_M32 = np.uint64(0xFFFFFFFF)
# PCG's default 128-bit multiplier, high and low words.
_MULT_HI = np.uint64(0x2360ED051FC65DA4)
_MULT_LO = np.uint64(0x4385DF649FCCF645)
# SeedSequence's hash constants (numpy.random.bit_generator).
_INIT_A, _MULT_A = np.uint64(0x43B0D7E5), np.uint64(0x931E8875)
_INIT_B, _MULT_B = np.uint64(0x8B51F9DD), np.uint64(0x58F38DED)
_MIX_L, _MIX_R = np.uint64(0xCA01F9DD), np.uint64(0x4973F715)


@njit(cache=True, error_model="numpy")
def _mul_wide(a, b):
    """(high, low) words of the 128-bit product of the uint64 a and b."""
    a0, a1 = a & _M32, a >> np.uint64(32)
    b0, b1 = b & _M32, b >> np.uint64(32)
    p00, p01, p10, p11 = a0 * b0, a0 * b1, a1 * b0, a1 * b1
    mid = (p00 >> np.uint64(32)) + (p01 & _M32) + (p10 & _M32)
    low = (mid << np.uint64(32)) | (p00 & _M32)
    high = p11 + (p01 >> np.uint64(32)) + (p10 >> np.uint64(32)) + (mid >> np.uint64(32))
    return high, low


@njit(cache=True, error_model="numpy")
def _advance(s):
    """One LCG step: state ← state · multiplier + increment (mod 2¹²⁸)."""
    high, low = _mul_wide(s[1], _MULT_LO)
    high = high + s[1] * _MULT_HI + s[0] * _MULT_LO
    total = low + s[3]
    carry = np.uint64(1) if total < low else np.uint64(0)
    s[0] = high + s[2] + carry
    s[1] = total


@njit(cache=True, error_model="numpy")
def _next_uint64(s):
    _advance(s)
    x = s[0] ^ s[1]
    rot = s[0] >> np.uint64(58)
    return (x >> rot) | (x << ((np.uint64(64) - rot) & np.uint64(63)))


@njit(cache=True, error_model="numpy")
def _next_double(s):
    return (_next_uint64(s) >> np.uint64(11)) * (1.0 / 9007199254740992.0)


@njit(cache=True, error_model="numpy")
def _next_uint32(s):
    if s[4] != 0:
        s[4] = 0
        return s[5]
    v = _next_uint64(s)
    s[4] = 1
    s[5] = v >> np.uint64(32)
    return v & _M32


@njit(cache=True, error_model="numpy")
def _bounded(s, low, high):
    """numpy's integers(low, high) for a range below 2³² (Lemire's method, 32-bit)."""
    span = np.uint64(high - low - 1)
    if span == 0:
        return low
    excl = span + np.uint64(1)
    m = _next_uint32(s) * excl
    leftover = m & _M32
    if leftover < excl:
        threshold = (_M32 - span) % excl
        while leftover < threshold:
            m = _next_uint32(s) * excl
            leftover = m & _M32
    return low + np.int64(m >> np.uint64(32))


@njit(cache=True, error_model="numpy")
def _hashmix(v, h, mult):
    v = v ^ h
    h = (h * mult) & _M32
    v = (v * h) & _M32
    return v ^ (v >> np.uint64(16)), h


@njit(cache=True, error_model="numpy")
def seeded(seed):
    """The state (6,) uint64 of ``numpy.random.default_rng(seed)``, seed in [0, 2⁶³)."""
    words = np.zeros(2, dtype=np.uint64)
    words[0] = np.uint64(seed) & _M32
    words[1] = np.uint64(seed) >> np.uint64(32)
    count = 2 if words[1] != 0 else 1
    pool = np.zeros(4, dtype=np.uint64)  # SeedSequence's entropy pool
    h = _INIT_A
    for i in range(4):
        pool[i], h = _hashmix(words[i] if i < count else np.uint64(0), h, _MULT_A)
    for i_src in range(4):
        for i_dst in range(4):
            if i_src != i_dst:
                v, h = _hashmix(pool[i_src], h, _MULT_A)
                r = (_MIX_L * pool[i_dst] - _MIX_R * v) & _M32
                pool[i_dst] = r ^ (r >> np.uint64(16))
    words32 = np.zeros(8, dtype=np.uint64)  # generate_state(4, uint64), as 32-bit words
    h = _INIT_B
    for i in range(8):
        words32[i], h = _hashmix(pool[i % 4], h, _MULT_B)
    seed_hi, seed_lo = words32[0] | (words32[1] << np.uint64(32)), words32[2] | (words32[3] << np.uint64(32))
    seq_hi, seq_lo = words32[4] | (words32[5] << np.uint64(32)), words32[6] | (words32[7] << np.uint64(32))
    s = np.zeros(6, dtype=np.uint64)
    s[2] = (seq_hi << np.uint64(1)) | (seq_lo >> np.uint64(63))  # increment = 2·seq + 1
    s[3] = (seq_lo << np.uint64(1)) | np.uint64(1)
    _advance(s)
    low = s[1] + seed_lo
    s[0] = s[0] + seed_hi + (np.uint64(1) if low < s[1] else np.uint64(0))
    s[1] = low
    _advance(s)
    return s


def uniform(rng, low, high):
    """``rng.uniform(low, high)``: a Generator's, or a :func:`seeded` state's draw."""
    if isinstance(rng, np.random.Generator):
        return rng.uniform(low, high)
    return low + (high - low) * _next_double(rng)


def integers(rng, low, high):
    """``rng.integers(low, high)`` (high exclusive, a range below 2³²)."""
    if isinstance(rng, np.random.Generator):
        return rng.integers(low, high)
    return _bounded(rng, low, high)


@overload(uniform)
def _uniform(rng, low, high):
    if isinstance(rng, types.NumPyRandomGeneratorType):
        return lambda rng, low, high: rng.uniform(low, high)
    return lambda rng, low, high: low + (high - low) * _next_double(rng)


@overload(integers)
def _integers(rng, low, high):
    if isinstance(rng, types.NumPyRandomGeneratorType):
        return lambda rng, low, high: rng.integers(low, high)
    return lambda rng, low, high: _bounded(rng, low, high)
