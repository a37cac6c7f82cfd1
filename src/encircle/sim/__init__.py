"""The simulation loop and recorded trajectories."""

from .simulator import DEFAULT_EVADER, DEFAULT_PURSUERS, Result, observe, simulate
from .trajectory import Trajectory, load_trajectory

__all__ = ["DEFAULT_EVADER", "DEFAULT_PURSUERS", "Result", "Trajectory", "load_trajectory", "observe", "simulate"]
