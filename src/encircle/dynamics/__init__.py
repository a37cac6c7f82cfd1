"""Robot models: one small model per file (pure functions of explicit state).

==============  ==========================================================  =====================
module          state / input                                               paper
==============  ==========================================================  =====================
``triple``      x = [p, v, a] ∈ R⁶ (x, y interleaved), jerk j ∈ R²          Eq. (18)
``unicycle``    (x, y, θ), inputs (v, ω)                                    §VII mobile robots
==============  ==========================================================  =====================

The single integrator (Eq. 16) needs no model of its own: it is the clamp in
:mod:`encircle.control.clamp`.
"""

from . import triple, unicycle

__all__ = ["triple", "unicycle"]
