"""Bounds that every pursuer strategy is measured against (docs/strongest.md).

=========================  ===============================================================
:func:`escape_run`         a straight run at the evader's full speed that leaves the
                           escape window before any pursuer, whatever it does, can be
                           within r_c of the evader: the start is *escapable*, and no
                           strategy can promise a capture from it
:func:`hindsight_time`     the earliest moment any pursuer, flying straight from its start
                           through no obstacle, could be within r_c of the path the evader
                           actually ran: no team catches that path sooner
=========================  ===============================================================

The escape certificate: with k = v_p / v_e, a run y(s) = p_e + s·u (s ∈ [0, L], L the
distance to just outside the window) is safe when

    ‖p_i − y‖ − r_c  >  k · ‖y − p_e‖      at every point y of the run, for every pursuer i,

that is, every pursuer's dominance radius along u (``strategies.blockade.dominance_radii``)
lies beyond L, and every point keeps more than r_e from every obstacle. A pursuer would have to cover
‖p_i − y‖ − r_c by the time the evader is at y, at speed v_p; obstacles only slow it
further. Every point of the run is also nearer the evader than any pursuer can be by
then, so it stays inside the evader's own Voronoi cell and an evader confined to that
cell can take it. The certificate is sufficient, not necessary: it may miss a start that
a bent path escapes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..geometry.polygon import signed_distance
from ..strategies.blockade import dominance_radii, window_room
from ..world.scenario import Scenario

__all__ = ["EscapeRun", "escape_run", "hindsight_time"]


@dataclass(frozen=True)
class EscapeRun:
    """A certified straight escape: unit ``direction`` (2,), ``length`` [m] of the run from
    the evader's start to ``end`` (2,), just outside the escape window."""

    direction: np.ndarray
    length: float
    end: np.ndarray


def escape_run(scenario: Scenario, directions: int = 1440, spacing: float = 0.01) -> EscapeRun | None:
    """The shortest certified straight escape of the scenario's start (module docstring),
    or None. Directions every 360°/``directions``; the obstacle clearance is checked at
    points every ``spacing`` [m], with that spacing as margin. One evader, an escape
    window and v_p > v_e are required (ValueError otherwise)."""
    if scenario.escape is None or scenario.evader.size != 1:
        raise ValueError(f"{scenario.name}: an escape bound needs one evader and an escape window")
    v_p, v_e = float(scenario.pursuers.max_speed), float(scenario.evader.max_speed)
    if not v_p > v_e > 0:
        raise ValueError(f"{scenario.name}: an escape bound needs pursuers faster than the evader")
    e = scenario.evader.positions[0]
    theta = np.arange(directions) * (2.0 * np.pi / directions)
    u = np.column_stack([np.cos(theta), np.sin(theta)])
    length = window_room(e, u, scenario.escape) + v_e * scenario.dt  # one step beyond the window's edge
    # ‖p_i − y‖ − r_c − k‖y − p_e‖ falls strictly along a run (k > 1), so the condition holds
    # on the whole run exactly when every pursuer's dominance radius lies beyond its end
    rho = dominance_radii(scenario.pursuers.positions, e, v_p / v_e, float(scenario.capture_radius), u)
    reach = rho.min(axis=0)
    r_e = float(scenario.evader.radii[0])
    for j in np.argsort(length, kind="stable"):
        if not reach[j] > length[j]:
            continue
        y = e[None, :] + np.arange(0.0, length[j] + 1e-12, spacing)[:, None] * u[j][None, :]
        if all(signed_distance(o, q) > r_e + spacing for o in scenario.obstacles for q in y):
            return EscapeRun(u[j].copy(), float(length[j]), e + length[j] * u[j])
    return None


def hindsight_time(trajectory) -> float:
    """The first sample t [s] of a trajectory (one evader) with min_i ‖p_i(0) − e(t)‖ −
    r_c ≤ v_p · t; the last sample's time if there is none. Never later than the
    trajectory's capture time."""
    sc = trajectory.scenario
    start = trajectory.pursuers[0]
    e = trajectory.evader
    d = np.hypot(e[:, None, 0] - start[None, :, 0], e[:, None, 1] - start[None, :, 1]).min(axis=1)
    reach = d - sc.capture_radius <= sc.pursuers.max_speed * trajectory.t + 1e-9
    return float(trajectory.t[int(np.argmax(reach))] if reach.any() else trajectory.t[-1])
