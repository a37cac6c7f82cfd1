"""The world process: integrates every robot's commanded motion and publishes ground
truth, standing in for the robots' bases and a motion-capture system.

Each step k it publishes every robot's pose on ``rt/mocap/<robot>/pose`` stamped k·Δt,
waits until it holds the k-th ``rt/<robot>/cmd_vel`` of every robot (lock-step), moves
each robot by p + v·Δt (v saturated at the robot's top speed) and checks the events of
:func:`encircle.simulate` (capture, escape, timeout) in the same way. It stops on an
event or Ctrl-C and then says so on ``rt/encircle/status`` (``std_msgs/String``,
``"done <outcome> <step>"``).

Latency: for every robot and step it records the time from publishing the ground-truth
poses of step k to receiving that robot's command of step k (the round trip through
localisation, the pose exchange and planning).
"""

from __future__ import annotations

import contextlib
import math
import time
from dataclasses import dataclass, field

import numpy as np

from ..core import observe
from ..dynamics.single import saturate
from ..dynamics.single import step as integrate
from ..metrics import Metrics, compute_metrics
from ..sim.trajectory import Trajectory
from ..world.scenario import Scenario
from .messages import STATUS_TOPIC, PoseStamped, String, Twist, cmd_topic, lockstep_qos, mocap_topic, pose_stamped

__all__ = ["WorldProcess", "WorldResult"]


@dataclass(frozen=True, eq=False)
class WorldResult:
    """The run: trajectory, metrics, outcome, and latencies (steps, robots) [s]."""

    trajectory: Trajectory
    metrics: Metrics
    outcome: str
    latencies: np.ndarray
    wall_time: float
    meta: dict = field(default_factory=dict)

    def latency_summary(self) -> dict[str, float]:
        lat = self.latencies[np.isfinite(self.latencies)]
        if lat.size == 0:
            return {"median_ms": math.nan, "p95_ms": math.nan, "samples": 0}
        return {
            "median_ms": 1e3 * float(np.median(lat)),
            "p95_ms": 1e3 * float(np.percentile(lat, 95)),
            "samples": int(lat.size),
        }


class WorldProcess:
    """Ground truth for ``scenario``'s robots, published on ``domain``."""

    def __init__(self, scenario: Scenario, names: list[str], domain: int, max_time: float | None = None):
        from cyclonedds.core import InstanceState, ReadCondition, SampleState, ViewState, WaitSet
        from cyclonedds.domain import DomainParticipant
        from cyclonedds.pub import DataWriter
        from cyclonedds.sub import DataReader
        from cyclonedds.topic import Topic

        self.scenario = scenario
        self.names = names
        self.max_steps = scenario.max_steps if max_time is None else math.ceil(max_time / scenario.dt - 1e-9)
        self.participant = dp = DomainParticipant(domain)
        qos = lockstep_qos()
        self.mocap = [DataWriter(dp, Topic(dp, mocap_topic(n), PoseStamped, qos=qos), qos=qos) for n in names]
        self.commands = [DataReader(dp, Topic(dp, cmd_topic(n), Twist, qos=qos), qos=qos) for n in names]
        self.status = DataWriter(
            dp, Topic(dp, STATUS_TOPIC, String, qos=lockstep_qos(depth=4)), qos=lockstep_qos(depth=4)
        )
        self.waitset = WaitSet(dp)
        mask = SampleState.Any | ViewState.Any | InstanceState.Any
        self._conditions = [ReadCondition(r, mask) for r in self.commands]
        for c in self._conditions:
            self.waitset.attach(c)

    def wait_for_robots(self, timeout: float = 60.0) -> None:
        """Block until every robot's node has subscribed to its pose and publishes commands."""
        deadline = time.monotonic() + timeout
        while True:
            ready = all(w.get_publication_matched_status().current_count > 0 for w in self.mocap) and all(
                r.get_subscription_matched_status().current_count > 0 for r in self.commands
            )
            if ready:
                return
            if time.monotonic() > deadline:
                missing = [
                    n
                    for n, w, r in zip(self.names, self.mocap, self.commands)
                    if not (
                        w.get_publication_matched_status().current_count
                        and r.get_subscription_matched_status().current_count
                    )
                ]
                raise TimeoutError(f"robots not up after {timeout:.0f} s: {', '.join(missing)}")
            time.sleep(0.02)

    def run(self, progress=None, progress_every: int = 50, command_timeout: float = 30.0) -> WorldResult:
        """Run to capture, escape, timeout or Ctrl-C. ``progress(line)`` gets status lines."""
        from cyclonedds.util import duration

        sc = self.scenario
        dt, n = sc.dt, sc.pursuers.size
        R = n + 1
        P = np.array(sc.pursuers.positions, dtype=np.float64)
        e = np.array(sc.evader.positions[0], dtype=np.float64)
        P_hist, E_hist, d_e = [P.copy()], [e.copy()], [observe(0.0, 0, P, e).encirclement_distance]
        latencies = np.full((self.max_steps, R), np.nan)
        counts = np.zeros(R, dtype=np.int64)
        r_c2 = sc.capture_radius**2
        outcome, k = "timeout", 0
        start = time.perf_counter()
        try:
            while k < self.max_steps:
                positions = np.vstack([P, e[None, :]])
                t_pub = time.perf_counter()
                for r in range(R):
                    self.mocap[r].write(pose_stamped(positions[r, 0], positions[r, 1], k * dt))
                v = np.full((R, 2), np.nan)
                deadline = time.monotonic() + command_timeout
                while np.isnan(v[:, 0]).any():
                    if time.monotonic() > deadline:
                        late = [self.names[r] for r in range(R) if np.isnan(v[r, 0])]
                        raise TimeoutError(
                            f"no command of step {k} from {', '.join(late)} within {command_timeout:.0f} s"
                        )
                    self.waitset.wait(duration(seconds=1))
                    for r, reader in enumerate(self.commands):
                        for s in reader.take(64):
                            if not isinstance(s, Twist):
                                continue
                            if counts[r] == k:  # the k-th command of robot r is for step k
                                v[r] = (s.linear.x, s.linear.y)
                                latencies[k, r] = time.perf_counter() - t_pub
                            counts[r] += 1
                P = np.array([integrate(P[i], saturate(v[i], sc.pursuers.max_speed), dt) for i in range(n)])
                e = integrate(e, saturate(v[n], sc.evader.max_speed), dt)
                k += 1
                P_hist.append(P.copy())
                E_hist.append(e.copy())
                d_e.append(observe(k * dt, k, P, e).encirclement_distance)
                if progress is not None and k % progress_every == 0:
                    d_c = float(np.sqrt(np.min(((P - e) ** 2).sum(axis=1))))
                    progress(f"step {k:5d}  t = {k * dt:6.1f} s  d_c = {d_c:6.2f} m  d_e = {d_e[-1]:6.2f} m")
                dc2 = np.min((P[:, 0] - e[0]) ** 2 + (P[:, 1] - e[1]) ** 2)
                if dc2 <= r_c2:
                    outcome = "captured"
                    break
                if sc.escape is not None and not (
                    sc.escape.xmin <= e[0] <= sc.escape.xmax and sc.escape.ymin <= e[1] <= sc.escape.ymax
                ):
                    outcome = "escaped"
                    break
        except KeyboardInterrupt:
            outcome = "stopped"
        finally:
            self.status.write(String(f"done {outcome} {k}"))
            # Best effort: the launcher reaps the nodes anyway.
            with contextlib.suppress(Exception):
                self.status.wait_for_acks(duration(seconds=1))
        wall = time.perf_counter() - start
        T = len(P_hist)
        traj = Trajectory(
            scenario=sc,
            t=np.round(np.arange(T) * dt, 9),
            pursuers=np.array(P_hist),
            evader=np.array(E_hist),
            encirclement_distance=np.array(d_e),
            phase=np.full(T, -1, dtype=np.int8),
            box=np.full((T, 4), np.nan),
            meta={"runtime": "ros", "names": self.names},
        )
        metrics = compute_metrics(traj, planner_ms_per_step=1e3 * wall / max(k, 1))
        return WorldResult(traj, metrics, outcome, latencies[:k], wall)
