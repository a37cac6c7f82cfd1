"""``python -m encircle.ros ARGS`` is ``encircle ros ARGS`` (how the launcher starts processes)."""

import sys

from ..cli import cli

cli(["ros", *sys.argv[1:]], prog_name="encircle")
