"""Experiments: trials as data, comparisons, sweeps, stores and reports."""
