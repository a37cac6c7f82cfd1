"""README.md and docs/*.md: their code blocks run as tests (tests/_docs.py says how)."""

import os
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent / "tests"))
os.environ.setdefault("MPLBACKEND", "Agg")

from _docs import docs_sybil

# The documentation's files are not modules to import (docs/encircle.launch.py needs ROS 2).
collect_ignore_glob = ["docs/*.py"]

pytest_collect_file = docs_sybil(["README.md", "docs/*.md"]).pytest()
