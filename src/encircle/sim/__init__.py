"""The closed loop (:mod:`.loop`, with its events in :mod:`.outcomes` and the planners'
inputs in :mod:`.planning`), one trial of it (:func:`simulate`) and recorded trajectories."""

from .loop import World
from .outcomes import events
from .planning import team_strategy, trial_rngs
from .simulator import Result, simulate
from .trajectory import Trajectory, load_trajectory

__all__ = ["Result", "Trajectory", "World", "events", "load_trajectory", "simulate", "team_strategy", "trial_rngs"]
