"""An interactive replay: one self-contained HTML file (no network) drawing on a canvas.

The page embeds, per sample, the positions, the OA-ECBVC cells and the box E recomputed
from the positions (:mod:`encircle.viz.frames`, which says what that means for strategies
other than ``oa-ecbvc``), the hull, each robot's speed and
distances, the phase, and the run's metrics; the template
(``replay_template.html``, package data) only draws them. The page exposes its state
as ``window.replay`` (``frame``, ``playing``, ``setFrame(k)``, ``play()``, ``pause()``)
and as ``data-frame`` / ``data-playing`` on ``<body>``.
"""

from __future__ import annotations

import math
from importlib import resources
from pathlib import Path

import numpy as np

from ..outputs import check_output, write_text
from ..text import script_json
from .frames import capture_index, clearances, frame_cells, optional_array, phase_labels, speeds
from .static import trajectory_limits

__all__ = ["REPLAY_SUFFIXES", "check_replay_path", "replay_data", "replay_html", "write_replay"]

_PLACEHOLDER = "/*__REPLAY_DATA__*/null"

#: The extensions of a replay page.
REPLAY_SUFFIXES = (".html", ".htm")


def check_replay_path(path: str | Path) -> Path:
    """``path`` if a replay page can be written there (:func:`encircle.outputs.check_output`)."""
    return check_output(path, REPLAY_SUFFIXES, "replay page")


def _rounded(a, digits: int = 3):
    """Nested lists of ``a`` rounded to ``digits``, non-finite values as None."""
    a = np.asarray(a, dtype=np.float64)
    with np.errstate(over="ignore", invalid="ignore"):
        rounded = np.round(a, digits)  # overflows to inf within 10**digits of the largest float
    out = rounded.astype(object)
    out[~np.isfinite(rounded)] = None
    return out.tolist()


def replay_data(traj, metrics=None) -> dict:
    """Everything the page draws, as plain JSON-ready data (coordinates in mm steps)."""
    from ..geometry.polygon import convex_hull
    from ..metrics import compute_metrics

    if metrics is None:
        metrics = compute_metrics(traj)
    sc = traj.scenario
    fc = frame_cells(traj)
    cl = clearances(traj)
    capture_k = capture_index(traj, metrics)
    T, n, _ = traj.pursuers.shape
    cells = [[_rounded(fc.polygon(k, i).reshape(-1)) for i in range(fc.counts.shape[1])] for k in range(T)]
    hulls = [
        convex_hull(np.ascontiguousarray(traj.pursuers[k])).tolist() if n >= 3 else list(range(n)) for k in range(T)
    ]
    headings = optional_array(traj, "pursuer_headings", "headings")
    m = {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in metrics.to_dict().items()}
    # Several evaders: every evader, its status and each group's box E (absent with one).
    several = (
        {"evaders": _rounded(traj.evaders), "evader_status": np.asarray(traj.evader_status).tolist()}
        | {"group_box": _rounded(fc.group_boxes) if fc.group_boxes is not None else None}
        if traj.evaders is not None
        else {}
    )
    return several | {
        "scenario": {
            "name": sc.name,
            "description": sc.description,
            "dt": sc.dt,
            "capture_radius": sc.capture_radius,
            "world": sc.world.as_array().tolist(),
            "pursuer_radii": np.asarray(sc.pursuers.radii).tolist(),
            "evader_radius": float(sc.evader.radii[0]),
        },
        "meta": {
            k: None if isinstance(v, float) and not math.isfinite(v) else v
            for k, v in traj.meta.items()
            if isinstance(v, (str, int, float, bool)) or v is None
        },
        "view": list(trajectory_limits(traj)),
        "obstacles": [_rounded(np.asarray(o).reshape(-1)) for o in sc.obstacles],
        "t": _rounded(traj.t, 6),
        "pursuers": _rounded(traj.pursuers),
        "evader": _rounded(traj.evader),
        "headings": _rounded(headings) if headings is not None and headings.shape == (T, n) else None,
        "cells": cells,
        "box": _rounded(fc.boxes),
        "box_from_eq8": fc.from_eq8.tolist(),
        "hull": hulls,
        "phase": phase_labels(traj, capture_k),
        "encirclement_distance": _rounded(traj.encirclement_distance),
        "speed": _rounded(speeds(traj)),
        "d_obstacle": _rounded(np.where(np.isfinite(cl.obstacle), cl.obstacle, np.nan)),
        "d_pursuer": _rounded(cl.pursuer),
        "d_evader": _rounded(cl.evader),
        "capture_frame": capture_k,
        "metrics": m,
    }


def replay_html(traj, metrics=None) -> str:
    """The replay page as one HTML string (see the module docstring)."""
    template = resources.files("encircle.viz").joinpath("replay_template.html").read_text(encoding="utf-8")
    # No "<", ">" or "&" in the payload: a name holding "</script>" or "<!--" cannot end
    # the element early or swallow the player script.
    payload = script_json(replay_data(traj, metrics))
    if _PLACEHOLDER not in template:  # pragma: no cover - a broken package
        raise RuntimeError("replay_template.html has no data placeholder")
    return template.replace(_PLACEHOLDER, payload)


def write_replay(traj, path: str | Path, metrics=None) -> Path:
    """Write the replay page to ``path`` (atomically: the whole page or none) and return it."""
    path = check_replay_path(path)
    return write_text(path, replay_html(traj, metrics))
