"""Imported by the local sweep pool's fork server before it forks any worker: one tiny
trial loads every compiled kernel (and the provenance is looked up) once, so workers
start warm instead of each loading the kernels during its first trial.

In the fork server (the driver's child, named by :data:`~encircle.experiments.pool.DRIVER_ENV`)
it first makes the server die with the driver and drop the driver's standard output and
error (:mod:`encircle.experiments.pool`), which the workers it forks then inherit.
"""

import os

from .pool import DRIVER_ENV, die_with_parent, quiet_stdio

if os.environ.get(DRIVER_ENV) == str(os.getppid()):  # the fork server, not a driver importing this
    die_with_parent()
    if os.environ.get(DRIVER_ENV) != str(os.getppid()):  # the driver died before the line above
        os._exit(3)
    quiet_stdio()
    from ..compiling import relay_compilation

    relay_compilation()  # the warm-up's compilations are announced by the driver

from .sweep import execute, provenance
from .trials import TrialSpec

provenance()
execute(TrialSpec.make("open", 0, max_time=0.2))  # never raises
