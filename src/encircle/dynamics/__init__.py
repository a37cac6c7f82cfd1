"""Robot models: one small model per file (pure functions of explicit state).

==============  ==========================================================  =====================
module          state / input                                               paper
==============  ==========================================================  =====================
``single``      x = p ∈ R², velocity v ∈ R²                                 Eq. (16)
``triple``      x = [p, v, a] ∈ R⁶ (x, y interleaved), jerk j ∈ R²          Eq. (18)
``unicycle``    (x, y, θ), inputs (v, ω)                                    §VII mobile robots
==============  ==========================================================  =====================

How each model is driven toward a goal inside its safe set (the movers) is
:mod:`encircle.control`.
"""

from . import single, triple, unicycle

__all__ = ["single", "triple", "unicycle"]
