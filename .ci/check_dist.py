"""Check that the built sdist and wheel in DIST carry every file of the package.

    python .ci/check_dist.py dist

Every file under src/encircle in this checkout (modules, the recipes, the replay
template, py.typed; caches aside) must be in the wheel as encircle/... and in the sdist
as NAME-VERSION/src/encircle/..., and the wheel must hold nothing else under encircle/.
Prints what it checked; exits 1 naming the files missing.
"""

from __future__ import annotations

import sys
import tarfile
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "src" / "encircle"


def expected() -> set[str]:
    """The package's files, relative to src/ (``encircle/recipes/paper/fig5.yaml``)."""
    return {
        p.relative_to(PACKAGE.parent).as_posix()
        for p in PACKAGE.rglob("*")
        if p.is_file() and "__pycache__" not in p.parts and p.suffix not in (".pyc", ".nbi", ".nbc")
    }


def main(dist: str) -> int:
    wheels = sorted(Path(dist).glob("encircle-*.whl"))
    sdists = sorted(Path(dist).glob("encircle-*.tar.gz"))
    if len(wheels) != 1 or len(sdists) != 1:
        print(f"{dist}: expected one wheel and one sdist, found {[p.name for p in wheels + sdists]}")
        return 1
    want = expected()
    with zipfile.ZipFile(wheels[0]) as whl:
        in_wheel = {n for n in whl.namelist() if n.startswith("encircle/")}
    with tarfile.open(sdists[0]) as sdist:
        top = sdists[0].name.removesuffix(".tar.gz")
        in_sdist = {n.removeprefix(f"{top}/src/") for n in sdist.getnames() if n.startswith(f"{top}/src/encircle/")}
    problems = [
        *(f"missing from {wheels[0].name}: {f}" for f in sorted(want - in_wheel)),
        *(f"missing from {sdists[0].name}: {f}" for f in sorted(want - in_sdist)),
        *(f"in {wheels[0].name} but not in the checkout: {f}" for f in sorted(in_wheel - want)),
    ]
    for line in problems:
        print(line)
    if problems:
        return 1
    data = sorted(f for f in want if not f.endswith(".py"))
    print(f"{wheels[0].name} and {sdists[0].name}: all {len(want)} package files, {len(data)} of them data files:")
    for f in data:
        print(f"  {f}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1] if len(sys.argv) > 1 else "dist"))
