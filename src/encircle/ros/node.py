"""One robot's planner as a DDS participant: ``encircle ros node``.

Subscribes to its own localisation (``rt/mocap/<robot>/pose`` by default — the world
process, or a real motion-capture system), republishes it on its pose topic
(``rt/<robot>/pose``, in the world frame) for its teammates, subscribes to every
teammate's pose topic, and publishes what it plans. Topics are templates
(``/{robot}/odom``) and each pose is a ``PoseStamped`` or an ``Odometry``
(:mod:`.robot_io`), in the world frame or in a robot's odom frame whose origin is
declared (``odom_origins``); a pose in any other frame stops the node with an error
naming the topic.

Two clocks:

- ``world`` (the simulated runtime, lock-step): the node plans once per new
  localisation stamp k·Δt, on the teammates' poses of step k; it waits up to
  ``pose_timeout`` seconds for them (``inf``: for ever, exact lock-step) and otherwise
  plans on the latest it has, treating each as ``age`` = (k − its step)·Δt old. It
  publishes its plan row on ``rt/<robot>/plan`` (``encircle_msgs/StepPlan``: goal and
  safe polygon, stamped k·Δt), which the world process executes with the scenario's
  robot model — any of ``single``, ``triple``, ``unicycle``.
- ``wall`` (a real robot): every Δt of wall time the node plans on the latest poses,
  their age taken from their stamps against the wall clock, and publishes the
  velocity command its base takes on ``rt/<robot>/cmd_vel`` (:class:`.robot_io.CommandShaper`:
  ``Twist`` or ``TwistStamped``, world or body frame; the single integrator or the
  unicycle).

Safe stops (``wall``). Every way out of :meth:`PlannerNode.run` — a message on
``rt/encircle/status`` (capture, escape, timeout), Ctrl-C, SIGTERM, the idle timeout,
a frame error, any exception — publishes a zero command and waits (up to 1 s) for the
readers to acknowledge it. While the robot's own pose is older than ``max_pose_age``
(by its stamp, or by when it arrived, whichever is older; default 3·Δt) the node
commands zero every Δt and says so; it resumes when fresh poses return. Teammates'
stale poses are handled by the planner (grown discs). A SIGKILL or a power cut cannot
send anything: a base needs its own command timeout too (``diff_drive_controller``'s
``cmd_vel_timeout``).

Fault injection for tests and demos: ``delay_steps`` publishes the robot's own pose
that many steps late, ``drop`` drops each own-pose message with that probability.
The node stops on a message on ``rt/encircle/status``, on Ctrl-C or SIGTERM, or after
``idle_timeout`` seconds without localisation (counted from the start too).
"""

from __future__ import annotations

import collections
import contextlib
import math
import signal
import sys
import threading
import time
from collections.abc import Callable

import numpy as np

from .fleet import NodeOptions, robot_ros_names
from .messages import (
    GAME_TOPIC,
    STATUS_TOPIC,
    GameState,
    Odometry,
    StepPlan,
    String,
    game_of,
    live_qos,
    lockstep_qos,
    mocap_topic,
    odometry,
    plan_topic,
    pose_stamped,
    sensor_qos,
    stamp_seconds,
    status_qos,
    step_plan,
)
from .planner import RobotPlanner
from .robot_io import POSE_TYPES, CommandShaper, PoseFrames, expand

__all__ = ["NodeOptions", "PlannerNode", "robot_ros_names", "terminate_as_interrupt"]

_POSES = tuple(POSE_TYPES.values())


class PlannerNode:
    """A :class:`~encircle.ros.planner.RobotPlanner` wired to DDS topics.

    ``log(line)`` gets what the node has to say (stops, stale poses); None: stderr.
    """

    def __init__(
        self,
        planner: RobotPlanner,
        names: list[str],
        domain: int,
        options: NodeOptions | None = None,
        log: Callable[[str], None] | None = None,
    ):
        from cyclonedds.core import InstanceState, ReadCondition, SampleState, ViewState, WaitSet
        from cyclonedds.domain import DomainParticipant
        from cyclonedds.pub import DataWriter
        from cyclonedds.sub import DataReader
        from cyclonedds.topic import Topic

        options = options or NodeOptions()
        sc = planner.scenario
        lockstep = options.clock == "world"
        team = sc.evader if planner.is_evader else sc.pursuers
        self.shaper = None
        if not lockstep:  # checks the model and the command options first
            self.shaper = CommandShaper(
                sc.dynamics,
                options.cmd_type,
                options.cmd_frame,
                options.world_frame,
                options.base_frame,
                team.max_speed,
                team.max_turn_rate,
                sc.dt,
            )
        for name, kind in {**options.pose_types, names[planner.index]: options.localisation_type}.items():
            if kind not in POSE_TYPES:
                raise ValueError(f"pose type of {name}: {kind!r}, expected one of {', '.join(POSE_TYPES)}")
        self.planner = planner
        self.names = names
        self.me = names[planner.index]
        self.options = options
        self.dt = sc.dt
        self.max_pose_age = 3 * sc.dt if options.max_pose_age is None else options.max_pose_age
        unknown = sorted(set(options.odom_origins) - set(names))
        if unknown:
            raise ValueError(f"odom origin of {', '.join(unknown)}: no such robot; robots are {', '.join(names)}")
        self.frames = PoseFrames(options.world_frame, options.odom_frame, options.odom_origins)
        self._log = log or (lambda line: print(f"{self.me}: {line}", file=sys.stderr, flush=True))
        self.participant = dp = DomainParticipant(domain)
        wqos = lockstep_qos()
        rqos = lockstep_qos() if lockstep else sensor_qos()
        pose_topics = [expand(options.pose_topic, n) for n in names]
        if len(set(pose_topics)) < len(names):
            raise ValueError(f"--pose-topic {options.pose_topic}: the robots' topics must differ (use {{robot}})")
        local_topic = options.localisation or mocap_topic(self.me)
        self.local_topic = local_topic
        self.republish = local_topic != pose_topics[planner.index]
        topics: dict[str, Topic] = {}

        def topic(name, kind):
            if name not in topics:
                topics[name] = Topic(dp, name, kind, qos=wqos)
            return topics[name]

        def kind_of(name):
            return POSE_TYPES[options.pose_types.get(name, "pose")]

        self.localisation = DataReader(dp, topic(local_topic, POSE_TYPES[options.localisation_type]), qos=rqos)
        self.team = {
            j: (pose_topics[j], DataReader(dp, topic(pose_topics[j], kind_of(name)), qos=rqos))
            for j, name in enumerate(names)
            if j != planner.index
        }
        self.pose_writer = None
        self._own_kind = kind_of(self.me)
        if self.republish:
            own = pose_topics[planner.index]
            self.pose_writer = DataWriter(dp, topic(own, self._own_kind), qos=wqos if lockstep else live_qos())
        # What the node publishes: its plan row for the world process, or a base's cmd_vel.
        if lockstep:
            self.command_writer = DataWriter(dp, topic(plan_topic(self.me), StepPlan), qos=wqos)
        else:
            assert self.shaper is not None
            cmd = expand(options.cmd_topic, self.me)
            self.command_writer = DataWriter(dp, topic(cmd, self.shaper.message_type), qos=live_qos())
        self.marker_writer = None
        if options.markers:
            from .markers import MarkerArray

            self.marker_writer = DataWriter(dp, topic(f"rt/{self.me}/markers", MarkerArray), qos=live_qos())
        # Two readers of the stop message: a transient-local one hears the world's even if
        # it matched late, a volatile one hears a stock `ros2 topic pub /encircle/status`.
        status = topic(STATUS_TOPIC, String)
        self.status_readers = [
            DataReader(dp, status, qos=lockstep_qos(depth=4)),
            DataReader(dp, status, qos=status_qos()),
        ]
        # Several evaders: the world's word on who is in the game (GameState, per step).
        self.game_reader = None
        if sc.evader.size > 1:
            self.game_reader = DataReader(dp, topic(GAME_TOPIC, GameState), qos=rqos)
        self.game = None  # (status, held) of the newest GameState
        self.game_stamp = -math.inf if self.game_reader is not None else math.inf
        self.waitset = WaitSet(dp)
        mask = SampleState.Any | ViewState.Any | InstanceState.Any
        readers = [self.localisation, *self.status_readers, *(r for _, r in self.team.values())]
        readers += [] if self.game_reader is None else [self.game_reader]
        self._conditions = [ReadCondition(r, mask) for r in readers]
        for c in self._conditions:
            self.waitset.attach(c)
        n1 = len(names)
        self.positions = np.array(np.vstack([sc.pursuers.positions, sc.evader.positions]))
        self.heading = 0.0  # [rad] the robot's own, from its localisation
        self.stamps = np.full(n1, -math.inf)  # [s] stamp of the latest pose of each robot
        self._own_arrival = -math.inf  # [s] monotonic time the latest own pose arrived
        self._outbox: collections.deque = collections.deque()
        self._rng = np.random.default_rng([options.fault_seed, planner.index])
        self.stopped = False
        self.holding = False  # commanding zero for a stale own pose
        self.steps = 0
        self.zeros = 0  # zero commands sent

    # -- input --------------------------------------------------------------------------
    def _wait(self, seconds: float) -> None:
        from cyclonedds.util import duration

        if seconds > 0:
            self.waitset.wait(duration(seconds=min(seconds, 3600.0)))

    def _drain(self) -> tuple[float, float, float, float] | None:
        """Take every pending sample; return the newest own localisation, if any, as
        (x [m], y [m], θ [rad], stamp [s]) in the world frame."""
        status = [m for r in self.status_readers for m in r.take(8)]
        if status:
            self.stopped = True
            said = [m.data for m in status if isinstance(m, String)]
            self._log(f"stopping: {said[-1] if said else 'the status writer left'}")
        frames = self.frames
        for j, (name, reader) in self.team.items():
            for s in reader.take(64):
                if not isinstance(s, _POSES):  # an instance-state sample carries no pose
                    continue
                x, y, _, stamp = frames.world_pose(s, self.names[j], name)
                if stamp >= self.stamps[j]:
                    self.stamps[j] = stamp
                    self.positions[j] = (x, y)
        if self.game_reader is not None:
            for s in self.game_reader.take(64):
                if isinstance(s, GameState) and stamp_seconds(s) >= self.game_stamp:
                    self.game_stamp, self.game = stamp_seconds(s), game_of(s)
        newest = None
        for s in self.localisation.take(64):
            if not isinstance(s, _POSES):
                continue
            newest = frames.world_pose(s, self.me, self.local_topic)
        return newest

    # -- output -------------------------------------------------------------------------
    def _publish_own(self, msg) -> None:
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
        cmd = self.planner.command(step, self.positions, ages, self.game)
        if self.shaper is None:
            plan = step_plan(
                step * self.dt, cmd.goal, cmd.safe, cmd.phase, cmd.box, cmd.tightened, cmd.searching, cmd.target,
                cmd.phases, cmd.boxes,
            )
            self.command_writer.write(plan)
        else:
            p = self.positions[self.planner.index]
            lx, ly, wz = self.shaper.velocity(p, self.heading, cmd.velocity, cmd.goal, cmd.safe)
            self.command_writer.write(self.shaper.message(now, lx, ly, wz))
        if self.marker_writer is not None:
            self._publish_markers(now, cmd)
        self.steps += 1

    def _publish_markers(self, t: float, cmd) -> None:
        from .markers import MarkerArray, delete_all, outline_marker, sphere_marker

        frame = self.options.world_frame
        colour = (0.9, 0.2, 0.2, 1.0) if self.planner.is_evader else (0.2, 0.4, 0.9, 1.0)
        self.marker_writer.write(  # type: ignore[union-attr]
            MarkerArray(
                [
                    delete_all(t, frame),
                    outline_marker(t, f"{self.me}/safe", 0, cmd.safe, colour, frame_id=frame),
                    sphere_marker(t, f"{self.me}/goal", 0, cmd.goal, 2 * self.planner.radius / 3, colour, frame),
                ]
            )
        )

    def send_zero(self) -> None:
        """Publish a zero command (a real robot's base stops), if this node commands one."""
        if self.shaper is None:
            return
        self.command_writer.write(self.shaper.zero(time.time()))
        self.zeros += 1

    def _safe_stop(self) -> None:
        from cyclonedds.util import duration

        if self.shaper is None:
            return
        self.send_zero()
        with contextlib.suppress(Exception):
            self.command_writer.wait_for_acks(duration(seconds=1))

    def _take_localisation(self, pose: tuple[float, float, float, float]) -> float:
        i = self.planner.index
        x, y, heading, stamp = pose
        self.positions[i] = (x, y)
        self.heading = heading
        self.stamps[i] = stamp
        self._own_arrival = time.monotonic()
        if self.republish:
            frame = self.options.world_frame
            if self._own_kind is Odometry:
                self._publish_own(odometry(x, y, stamp, frame, heading, self.options.base_frame))
            else:
                self._publish_own(pose_stamped(x, y, stamp, frame, heading))
        return self.stamps[i]

    def own_pose_age(self) -> float:
        """[s] how old the robot's own pose is: by its stamp against the wall clock, or by
        when it arrived, whichever is older (inf before the first)."""
        i = self.planner.index
        return max(time.time() - self.stamps[i], time.monotonic() - self._own_arrival)

    # -- loops --------------------------------------------------------------------------
    def run(self) -> int:
        """Run until stopped; returns the number of commands sent. Every way out sends a
        zero command first (wall clock)."""
        try:
            with terminate_as_interrupt():
                if self.options.clock == "world":
                    self._run_lockstep()
                else:
                    self._run_wall()
        except KeyboardInterrupt:
            self._log("stopping: interrupted")
        finally:
            self._safe_stop()
        return self.steps

    def _idle(self, last_heard: float) -> bool:
        idle = time.monotonic() - last_heard
        if idle > self.options.idle_timeout:
            self._log(f"stopping: no localisation on /{self.local_topic.removeprefix('rt/')} for {idle:.1f} s")
            return True
        return False

    def _run_lockstep(self) -> None:
        last_heard = time.monotonic()
        last_step = -1
        while not self.stopped:
            msg = self._drain()
            if msg is None:
                if self._idle(last_heard):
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
            # Lock-step: wait for every teammate's pose of this step (and, with several
            # evaders, the step's GameState), or the timeout.
            while not self.stopped and (np.any(self.stamps < t - 0.5 * self.dt) or self.game_stamp < t - 0.5 * self.dt):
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
            elif self._idle(last_heard):
                return
            now = time.monotonic()
            if now >= next_tick:
                age = self.own_pose_age()
                if age > self.max_pose_age:
                    if not self.holding:
                        what = "no own pose yet" if math.isinf(age) else f"own pose {age:.2f} s old"
                        self._log(f"{what} (limit {self.max_pose_age:.2f} s): commanding zero")
                        self.holding = True
                    self.send_zero()
                else:
                    if self.holding:
                        self._log("own pose fresh again: resuming")
                        self.holding = False
                    self._plan_and_send(step, time.time())
                    step += 1
                next_tick = max(next_tick + self.dt, now)  # never a burst after a stall
            self._wait(max(next_tick - time.monotonic(), 0.001))


@contextlib.contextmanager
def terminate_as_interrupt():
    """SIGTERM raises KeyboardInterrupt while inside (main thread only), so the ways out
    of a process stopped by its supervisor run as on Ctrl-C."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def interrupt(signum, frame):
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, interrupt)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)
