"""One robot's planner as a DDS participant: ``encircle ros node``.

Subscribes to its own localisation (``rt/mocap/<robot>/pose`` by default — the world
process, or a real motion-capture system), republishes it as ``rt/<robot>/pose`` for its
teammates, subscribes to every teammate's ``rt/<other>/pose``, and publishes what it
plans.

Two clocks:

- ``world`` (the simulated runtime, lock-step): the node plans once per new
  localisation stamp k·Δt, on the teammates' poses of step k; it waits up to
  ``pose_timeout`` seconds for them (``inf``: for ever, exact lock-step) and otherwise
  plans on the latest it has, treating each as ``age`` = (k − its step)·Δt old. It
  publishes its plan row on ``rt/<robot>/plan`` (``encircle_msgs/StepPlan``: goal and
  safe polygon, stamped k·Δt), which the world process executes with the scenario's
  robot model — any of ``single``, ``triple``, ``unicycle``.
- ``wall`` (a real robot): every Δt of wall time the node plans on the latest poses,
  their age taken from their stamps against the wall clock, and publishes its velocity
  on ``rt/<robot>/cmd_vel`` (``geometry_msgs/Twist``, world frame, m/s): a holonomic
  base, so the scenario's model must be the single integrator.

Fault injection for tests and demos: ``delay_steps`` publishes the robot's own pose
that many steps late, ``drop`` drops each own-pose message with that probability.
The node stops on a message on ``rt/encircle/status``, on Ctrl-C, or after
``idle_timeout`` seconds without localisation.
"""

from __future__ import annotations

import collections
import math
import time
from dataclasses import dataclass

import numpy as np

from ..world.scenario import Scenario
from .messages import (
    STATUS_TOPIC,
    PoseStamped,
    StepPlan,
    String,
    Twist,
    cmd_topic,
    lockstep_qos,
    mocap_topic,
    plan_topic,
    pose_stamped,
    pose_topic,
    sensor_qos,
    stamp_seconds,
    step_plan,
    twist,
)
from .planner import RobotPlanner

__all__ = ["NodeOptions", "PlannerNode", "robot_ros_names"]


def robot_ros_names(scenario: Scenario, names: list[str] | None = None) -> list[str]:
    """ROS names of the robots, pursuers then the evader (``pursuer_0`` … ``evader_0``)."""
    default = [f"pursuer_{i}" for i in range(scenario.pursuers.size)] + ["evader_0"]
    if names is None:
        return default
    if len(names) != len(default):
        raise ValueError(f"names: expected {len(default)} names (pursuers, then the evader), got {len(names)}")
    return list(names)


@dataclass(frozen=True)
class NodeOptions:
    """How a node runs (see the module docstring)."""

    clock: str = "world"  # "world" (lock-step on localisation stamps) or "wall"
    pose_timeout: float = 0.1  # [s] wait for teammates' current poses; inf = exact lock-step
    localisation: str | None = None  # DDS topic of the robot's own pose; None: rt/mocap/<robot>/pose
    delay_steps: int = 0  # publish the own pose this many steps late
    drop: float = 0.0  # probability of dropping each own-pose message
    idle_timeout: float = math.inf  # [s] stop after this long without localisation
    fault_seed: int = 0


class PlannerNode:
    """A :class:`~encircle.ros.planner.RobotPlanner` wired to DDS topics."""

    def __init__(self, planner: RobotPlanner, names: list[str], domain: int, options: NodeOptions = NodeOptions()):
        from cyclonedds.core import InstanceState, ReadCondition, SampleState, ViewState, WaitSet
        from cyclonedds.domain import DomainParticipant
        from cyclonedds.pub import DataWriter
        from cyclonedds.sub import DataReader
        from cyclonedds.topic import Topic

        if options.clock == "wall" and planner.scenario.dynamics != "single":
            raise ValueError(
                f"clock wall: a real base takes velocity commands (the single integrator), "
                f"not the {planner.scenario.dynamics!r} model's"
            )
        self.planner = planner
        self.names = names
        self.me = names[planner.index]
        self.options = options
        self.dt = planner.scenario.dt
        self.participant = dp = DomainParticipant(domain)
        lockstep = options.clock == "world"
        wqos = lockstep_qos()
        rqos = lockstep_qos() if lockstep else sensor_qos()
        local_topic = options.localisation or mocap_topic(self.me)
        self.republish = local_topic != pose_topic(self.me)

        def topic(name, kind):
            return Topic(dp, name, kind, qos=wqos)

        self.localisation = DataReader(dp, topic(local_topic, PoseStamped), qos=rqos)
        self.team = {
            j: DataReader(dp, topic(pose_topic(name), PoseStamped), qos=rqos)
            for j, name in enumerate(names)
            if j != planner.index
        }
        self.pose_writer = DataWriter(dp, topic(pose_topic(self.me), PoseStamped), qos=wqos) if self.republish else None
        # What the node publishes: its plan row for the world process, or a base's cmd_vel.
        kind, name = (StepPlan, plan_topic(self.me)) if lockstep else (Twist, cmd_topic(self.me))
        self.command_writer = DataWriter(dp, topic(name, kind), qos=wqos)
        self.status = DataReader(dp, topic(STATUS_TOPIC, String), qos=lockstep_qos(depth=4))
        self.waitset = WaitSet(dp)
        mask = SampleState.Any | ViewState.Any | InstanceState.Any
        self._conditions = [ReadCondition(r, mask) for r in [self.localisation, self.status, *self.team.values()]]
        for c in self._conditions:
            self.waitset.attach(c)
        n1 = len(names)
        self.positions = np.array(np.vstack([planner.scenario.pursuers.positions, planner.scenario.evader.positions]))
        self.stamps = np.full(n1, -math.inf)  # [s] stamp of the latest pose of each robot
        self._outbox: collections.deque = collections.deque()
        self._rng = np.random.default_rng([options.fault_seed, planner.index])
        self.stopped = False
        self.steps = 0

    # -- input --------------------------------------------------------------------------
    def _wait(self, seconds: float) -> None:
        from cyclonedds.util import duration

        if seconds > 0:
            self.waitset.wait(duration(seconds=min(seconds, 3600.0)))

    def _drain(self) -> PoseStamped | None:
        """Take every pending sample; return the newest own localisation, if any."""
        if self.status.take(8):
            self.stopped = True
        for j, reader in self.team.items():
            for s in reader.take(64):
                if isinstance(s, PoseStamped) and stamp_seconds(s) >= self.stamps[j]:
                    self.stamps[j] = stamp_seconds(s)
                    self.positions[j] = (s.pose.position.x, s.pose.position.y)
        newest = None
        for s in self.localisation.take(64):
            if isinstance(s, PoseStamped):
                newest = s
        return newest

    # -- output -------------------------------------------------------------------------
    def _publish_own(self, msg: PoseStamped) -> None:
        if self.pose_writer is None:
            return
        opt = self.options
        if opt.drop > 0 and self._rng.random() < opt.drop:
            return
        self._outbox.append(msg)
        while len(self._outbox) > opt.delay_steps:
            self.pose_writer.write(self._outbox.popleft())

    def _plan_and_send(self, step: int, now: float) -> None:
        ages = np.maximum(now - self.stamps, 0.0)
        ages[self.planner.index] = 0.0
        cmd = self.planner.command(step, self.positions, ages)
        if self.options.clock == "world":
            self.command_writer.write(step_plan(step * self.dt, cmd.goal, cmd.safe, cmd.phase, cmd.box, cmd.tightened))
        else:
            self.command_writer.write(twist(cmd.velocity[0], cmd.velocity[1]))
        self.steps += 1

    def _take_localisation(self, msg: PoseStamped) -> float:
        i = self.planner.index
        self.positions[i] = (msg.pose.position.x, msg.pose.position.y)
        self.stamps[i] = stamp_seconds(msg)
        if self.republish:
            self._publish_own(
                pose_stamped(msg.pose.position.x, msg.pose.position.y, stamp_seconds(msg), msg.header.frame_id)
            )
        return self.stamps[i]

    # -- loops --------------------------------------------------------------------------
    def run(self) -> int:
        """Run until stopped; returns the number of commands sent."""
        try:
            if self.options.clock == "world":
                self._run_lockstep()
            else:
                self._run_wall()
        except KeyboardInterrupt:
            pass
        return self.steps

    def _run_lockstep(self) -> None:
        last_heard = time.monotonic()
        last_step = -1
        while not self.stopped:
            msg = self._drain()
            if msg is None:
                if time.monotonic() - last_heard > self.options.idle_timeout:
                    return
                self._wait(0.5)
                continue
            last_heard = time.monotonic()
            t = self._take_localisation(msg)
            step = round(t / self.dt)
            if step <= last_step:
                continue
            last_step = step
            deadline = time.monotonic() + self.options.pose_timeout
            # Lock-step: wait for every teammate's pose of this step (or the timeout).
            while not self.stopped and np.any(self.stamps < t - 0.5 * self.dt):
                left = deadline - time.monotonic()
                if left <= 0:
                    break
                self._wait(left)
                early = self._drain()
                if early is not None:  # never happens in lock-step; keep the newest anyway
                    self._take_localisation(early)
            if self.stopped:
                return
            self._plan_and_send(step, t)

    def _run_wall(self) -> None:
        next_tick = time.monotonic()
        last_heard = time.monotonic()
        step = 0
        while not self.stopped:
            msg = self._drain()
            if msg is not None:
                self._take_localisation(msg)
                last_heard = time.monotonic()
            elif time.monotonic() - last_heard > self.options.idle_timeout:
                return
            if time.monotonic() >= next_tick and np.isfinite(self.stamps[self.planner.index]):
                self._plan_and_send(step, time.time())
                step += 1
                next_tick += self.dt
            self._wait(max(next_tick - time.monotonic(), 0.001))
