"""Regenerate the golden trajectories: ``python tests/golden/regenerate.py``.

Run it only when a change is *meant* to alter trajectories, and say why in the commit.
"""

from __future__ import annotations

import json
from pathlib import Path

import encircle

CASES = [
    {"scenario": "forest", "seed": 0, "pursuers": "oa-ecbvc", "evader": "voronoi-centroid"},
    {"scenario": "fig5", "seed": 7, "pursuers": "oa-ecbvc", "evader": "voronoi-centroid", "params": {"obstacles": 16}},
    {"scenario": "open", "seed": 3, "pursuers": "oa-ecbvc", "evader": "random-walk"},
    {"scenario": "tunnel", "seed": 0, "pursuers": "oa-ecbvc", "evader": "voronoi-centroid"},
]


def run(case: dict):
    sc = encircle.load_scenario(case["scenario"], seed=case["seed"], **case.get("params", {}))
    return encircle.simulate(sc, case["pursuers"], case["evader"], seed=case["seed"])


def record(case: dict) -> dict:
    r = run(case)
    traj = r.trajectory
    every = max(1, traj.steps // 20)
    return case | {
        "steps": traj.steps,
        "outcome": r.metrics.outcome,
        "capture_time": r.metrics.capture_time,
        "samples": list(range(0, traj.steps + 1, every)) + [traj.steps],
        "pursuer_positions": [traj.pursuers[k].tolist() for k in list(range(0, traj.steps + 1, every)) + [traj.steps]],
        "evader_positions": [traj.evader[k].tolist() for k in list(range(0, traj.steps + 1, every)) + [traj.steps]],
    }


if __name__ == "__main__":
    out = Path(__file__).with_name("trajectories.json")
    out.write_text(json.dumps([record(c) for c in CASES], indent=1))
    print(f"wrote {out}")
