"""Experiments: trials as data, comparisons, sweeps, stores and reports.

:func:`load_frame` reads a results database into a pandas DataFrame (pandas optional).
"""

from .export import load_frame

__all__ = ["load_frame"]
