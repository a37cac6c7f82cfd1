"""The closed loop (:mod:`.loop`), one trial of it (:func:`simulate`) and recorded trajectories."""

from .loop import World, events, team_strategy, trial_rngs
from .simulator import Result, simulate
from .trajectory import Trajectory, load_trajectory

__all__ = ["Result", "Trajectory", "World", "events", "load_trajectory", "simulate", "team_strategy", "trial_rngs"]
