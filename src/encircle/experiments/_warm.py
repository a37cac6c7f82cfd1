"""Imported by the local sweep pool's fork server before it forks any worker: one tiny
trial loads every compiled kernel (and the provenance is looked up) once, so workers
start warm instead of each loading the kernels during its first trial."""

from .sweep import execute, provenance
from .trials import TrialSpec

provenance()
execute(TrialSpec.make("open", 0, max_time=0.2))  # never raises
