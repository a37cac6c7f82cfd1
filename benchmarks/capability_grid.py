"""Count the cells of the capability grid that run and those refused, with the reasons.

pursuer × evader × robot model × {1, 3 evaders} × {global, R_s at its minimum, R_s = 6 m}
× {perfect, noisy positions}, the grid of ``tests/test_capability_grid.py`` (one short
trial per cell, 0.6 s of game time; the cell's scenario as that test builds it).

    python benchmarks/capability_grid.py             # the counts, and each reason with its count
    python benchmarks/capability_grid.py --cells     # also every refused cell
"""

from __future__ import annotations

import argparse
import collections
import itertools
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from test_capability_grid import CANNOT_EXIST, EVADER_PARAMS, EVADERS, MODELS, PURSUERS, SENSING, _scenario

import encircle


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cells", action="store_true", help="print every refused cell")
    args = parser.parse_args()
    ran, refused = 0, []
    cells = itertools.product(PURSUERS, MODELS, EVADERS, (1, 3), SENSING, (False, True))
    for seed, (pursuers, model, evader, m, sensing, noisy) in enumerate(cells):
        params = EVADER_PARAMS.get(evader)
        try:
            sc = _scenario(model, m, sensing, noisy, seed)
            encircle.simulate(sc, pursuers, evader, seed=seed, max_time=0.6, evader_params=params)
            ran += 1
        except encircle.InputError as e:
            refused.append(((pursuers, evader, model, m, sensing, noisy), str(e)))
    total = ran + len(refused)
    expected = sum(1 for cell, _ in refused if cell in CANNOT_EXIST)
    print(f"{ran} of {total} cells run, {len(refused)} refused ({expected} of them cells that cannot exist)")
    for reason, count in collections.Counter(r for _, r in refused).most_common():
        print(f"  {count:4d}  {reason}")
    if args.cells:
        for cell, reason in refused:
            print(cell, reason)


if __name__ == "__main__":
    main()
