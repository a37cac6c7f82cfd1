"""The world process: plays the robots' bases and a motion-capture system for the
decentralised runtime, stepping :class:`encircle.sim.loop.World` — the loop of
``encircle run`` — with the plans the robots' nodes send.

Each step k it publishes every robot's pose as sensed — the truth, or the scenario's
``uncertainty`` applied (one shared observation, :mod:`encircle.sim.sensing`) — on
``rt/mocap/<robot>/pose`` stamped k·Δt (every pursuer and every evader: it plays the
motion-capture system, also under a ``sensing`` key, where each node keeps only what its
robot senses and hears), waits until it holds the step-k ``rt/<robot>/plan``
(``encircle_msgs/StepPlan``) of every robot (lock-step), and advances the world: each
side's mover (the scenario's robot model, ``--dynamics``) executes its robots' goals
inside their safe polygons, actuation noise is applied, and the events of ``encircle
run`` (capture, escape, timeout; with several evaders each evader's, and the scenario's
``end`` rule) are checked by the same function. With several evaders it is also the
referee: before the poses of step k it publishes which evaders are in the game and the
disc each is kept clear by (``encircle_msgs/GameState`` on ``rt/encircle/game``). It
stops on an event or Ctrl-C and then says so on ``rt/encircle/status``
(``std_msgs/String``, ``"done <outcome> <step>"``, followed with several evaders by each
evader's state, ``in-game``, ``captured`` or ``escaped``, comma-separated).

With ``markers`` it also publishes, every step, box E, the pursuers' convex hull, the
obstacles and every evader (a sphere coloured by its state; with several evaders each
group's box E) as
``visualization_msgs/MarkerArray`` on ``rt/encircle/markers`` (:mod:`.markers`).

Latency: for every robot and step it records the time from publishing the poses of
step k to receiving that robot's plan of step k (the round trip through localisation,
the pose exchange and planning). Timing figures keep one meaning each across ``encircle
run`` and the runtime: ``planner_ms_per_step`` (the strategies' own planning time per
step in ``run``) is not measured here — the planning happens in the nodes' processes —
and is NaN; the world's wall time per lock-step step (poses out, every plan back, the
world advanced) is ``cycle_ms_per_step`` of :class:`WorldResult`.

Trust (docs/ros.md, "Trust"): a robot's plans are obeyed only from the participant that
announced itself as that robot — the first DDS participant seen both subscribing to
``rt/mocap/<robot>/pose`` and publishing ``rt/<robot>/plan`` — by that publication's
handle (each sample's ``sample_info.publication_handle``). Plans from any other
publication, and any ``rt/<robot>/cmd_vel`` publisher (the simulated runtime takes
plans, not velocity commands), are logged once each and ignored. This stops a stray or
careless process on the domain, not an attacker who impersonates a node before it
starts: that takes DDS Security.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..core import Plan
from ..errors import InputError
from ..metrics import Metrics, compute_metrics
from ..sim.loop import World
from ..sim.outcomes import IN_GAME
from ..sim.trajectory import Trajectory
from ..world.scenario import Scenario
from .messages import (
    GAME_TOPIC,
    STATUS_TOPIC,
    GameState,
    PoseStamped,
    StepPlan,
    String,
    Twist,
    cmd_topic,
    game_state,
    lockstep_qos,
    mocap_topic,
    plan_topic,
    pose_stamped,
    sensor_qos,
    stamp_seconds,
)

__all__ = ["EVADER_STATES", "MARKER_TOPIC", "WorldProcess", "WorldResult", "scene_markers", "side_plan", "status_line"]

#: Where the world process draws the scene (``--markers``).
MARKER_TOPIC = "rt/encircle/markers"


@dataclass(frozen=True, eq=False)
class WorldResult:
    """The run: trajectory, metrics, outcome, and latencies (steps, robots) [s]."""

    trajectory: Trajectory
    metrics: Metrics
    outcome: str
    latencies: np.ndarray
    wall_time: float

    @property
    def cycle_ms_per_step(self) -> float:
        """[ms] the world's wall time per lock-step step: the poses published, every
        robot's plan received, the world advanced (NaN before the first step)."""
        return 1e3 * self.wall_time / self.trajectory.steps if self.trajectory.steps else math.nan
    meta: dict = field(default_factory=dict)

    def report(self, started_at: float) -> dict:
        """What ``encircle ros world --result`` writes (with :func:`~encircle.text.output_json`:
        a non-finite latency, no samples, becomes null named under ``non_finite``)."""
        return {
            "outcome": self.outcome,
            "steps": self.trajectory.steps,
            "metrics": self.metrics.to_dict(),
            "latency": self.latency_summary(),
            "wall_time": self.wall_time,
            "cycle_ms_per_step": self.cycle_ms_per_step,
            "started_at": started_at,
        }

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
    """The world of ``scenario``'s robots (trial ``seed``), published on ``domain``;
    ``log(line)`` hears about foreign publishers (None: stderr)."""

    def __init__(
        self,
        scenario: Scenario,
        names: list[str],
        domain: int,
        max_time: float | None = None,
        seed: int = 0,
        markers: bool = False,
        log: Callable[[str], None] | None = None,
    ):
        from cyclonedds.core import InstanceState, ReadCondition, SampleState, ViewState, WaitSet
        from cyclonedds.domain import DomainParticipant
        from cyclonedds.pub import DataWriter
        from cyclonedds.sub import DataReader
        from cyclonedds.topic import Topic

        self.world = World(scenario, seed=seed, max_time=max_time)
        self.names = names
        self.participant = dp = DomainParticipant(domain)
        qos = lockstep_qos()
        self.mocap = [DataWriter(dp, Topic(dp, mocap_topic(n), PoseStamped, qos=qos), qos=qos) for n in names]
        self.plans = [DataReader(dp, Topic(dp, plan_topic(n), StepPlan, qos=qos), qos=qos) for n in names]
        self.status = DataWriter(
            dp, Topic(dp, STATUS_TOPIC, String, qos=lockstep_qos(depth=4)), qos=lockstep_qos(depth=4)
        )
        self.game = None
        if self.world.several:  # the referee's word: who is in the game, the held discs
            self.game = DataWriter(dp, Topic(dp, GAME_TOPIC, GameState, qos=qos), qos=qos)
        self.markers = None
        if markers:
            from .markers import MarkerArray
            from .messages import live_qos

            self.markers = DataWriter(dp, Topic(dp, MARKER_TOPIC, MarkerArray, qos=qos), qos=live_qos())
        # Only to notice velocity commands sent to the robots' bases, which are not obeyed here.
        self.commands = [DataReader(dp, Topic(dp, cmd_topic(n), Twist), qos=sensor_qos()) for n in names]
        self._log = log or (lambda line: print(f"world: {line}", file=sys.stderr, flush=True))
        #: Per robot, the publication handle of its node's plans (module docstring, trust).
        self.bound: list[int | None] = [None] * len(names)
        self._reported: set[tuple[int, int]] = set()
        self.waitset = WaitSet(dp)
        mask = SampleState.Any | ViewState.Any | InstanceState.Any
        self._conditions = [ReadCondition(r, mask) for r in self.plans]
        for c in self._conditions:
            self.waitset.attach(c)

    def wait_for_robots(self, timeout: float = 60.0, progress=None) -> None:
        """Block until every robot's node has subscribed to its pose and publishes plans;
        ``progress(line)`` hears how many are up every 5 s while it waits."""
        deadline = time.monotonic() + timeout
        next_report = time.monotonic() + 5.0
        while True:
            up = [self._bind(r) for r in range(len(self.names))]
            if all(up):
                return
            if progress is not None and time.monotonic() > next_report:
                progress(f"discovery: {sum(up)} of {len(up)} robots up")
                next_report += 5.0
            if time.monotonic() > deadline:
                missing = [n for n, handle in zip(self.names, self.bound) if handle is None]
                raise TimeoutError(f"robots not up after {timeout:.0f} s: {', '.join(missing)}")
            time.sleep(0.02)

    def _bind(self, r: int) -> bool:
        """Whether robot ``r``'s node is up; binds its plans to the node's publication
        the first time one participant both reads its pose and publishes its plan."""
        if self.bound[r] is not None:
            return True
        readers = set()
        for h in self.mocap[r].get_matched_subscriptions():
            with contextlib.suppress(Exception):  # the endpoint may have gone meanwhile
                readers.add(self.mocap[r].get_matched_subscription_data(h).participant_key)
        announced = []
        for h in self.plans[r].get_matched_publications():
            with contextlib.suppress(Exception):
                if self.plans[r].get_matched_publication_data(h).participant_key in readers:
                    announced.append(h)
        if len(announced) > 1:
            raise InputError(
                f"ros world: {len(announced)} participants announce themselves as {self.names[r]} (read "
                f"/mocap/{self.names[r]}/pose and publish /{self.names[r]}/plan); expected one, its node"
            )
        if announced:
            self.bound[r] = _unsigned(announced[0])
            self._log(f"{self.names[r]}: obeying the plans of participant {self._participant(r, announced[0])}")
        return bool(announced)

    def _participant(self, r: int, handle: int) -> str:
        try:
            return str(self.plans[r].get_matched_publication_data(_signed(handle)).participant_key)
        except Exception:
            return f"(publication {handle}, gone)"

    def _foreign(self, r: int, handle: int, what: str) -> None:
        """Log, once per publication, a publisher robot ``r`` does not obey."""
        if (r, handle) not in self._reported:
            self._reported.add((r, handle))
            self._log(f"{self.names[r]}: ignoring {what}")

    def _check_commands(self) -> None:
        for r, reader in enumerate(self.commands):
            for h in reader.get_matched_publications():
                if (r, _unsigned(h)) not in self._reported:
                    try:
                        who = str(reader.get_matched_publication_data(h).participant_key)
                    except Exception:
                        who = f"(publication {h}, gone)"
                    self._foreign(r, _unsigned(h), f"a publisher of /{self.names[r]}/cmd_vel, participant {who} (this "
                                        "runtime executes the nodes' plans, not velocity commands)")
            with contextlib.suppress(Exception):
                reader.take(64)  # never obeyed; keep the queue empty

    def run(self, progress=None, progress_every: int = 50, command_timeout: float = 30.0) -> WorldResult:
        """Run to capture, escape, timeout or Ctrl-C. ``progress(line)`` gets status lines."""
        from cyclonedds.util import duration

        world = self.world
        sc = world.scenario
        dt, n = sc.dt, sc.pursuers.size
        R = n + sc.evader.size
        latencies = np.full((world.max_steps, R), np.nan)
        start = time.perf_counter()
        outcome = "running"
        try:
            while world.outcome == "running":
                k = world.step
                seen = world.observe()
                positions = np.vstack([seen.pursuers, seen.evader[None, :] if seen.evaders is None else seen.evaders])
                if self.game is not None:
                    self.game.write(game_state(k * dt, world.status, world.evader_radii))
                t_pub = time.perf_counter()
                for r in range(R):
                    self.mocap[r].write(pose_stamped(positions[r, 0], positions[r, 1], k * dt))
                rows: list[StepPlan | None] = [None] * R
                deadline = time.monotonic() + command_timeout
                while any(row is None for row in rows):
                    if time.monotonic() > deadline:
                        late = [self.names[r] for r in range(R) if rows[r] is None]
                        raise TimeoutError(f"no plan of step {k} from {', '.join(late)} within {command_timeout:.0f} s")
                    self.waitset.wait(duration(seconds=1))
                    for r, reader in enumerate(self.plans):
                        for s in reader.take(64):
                            h = s.sample_info.publication_handle
                            if h != self.bound[r]:
                                self._foreign(r, h, f"plans from participant {self._participant(r, h)}: only "
                                                    f"{self.names[r]}'s node is obeyed")
                                continue
                            if isinstance(s, StepPlan) and rows[r] is None and round(stamp_seconds(s) / dt) == k:
                                rows[r] = s
                                latencies[k, r] = time.perf_counter() - t_pub
                self._check_commands()
                p_plan = side_plan(rows[:n], world.scene.max_vertices)  # type: ignore[arg-type]
                if self.markers is not None:
                    evaders = positions[n:]
                    box = p_plan.info.get("boxes", p_plan.info.get("box"))
                    self.markers.write(scene_markers(k * dt, sc, seen.pursuers, box, evaders, world.status))
                e_plan = side_plan(rows[n:], world.scene.max_vertices)  # type: ignore[arg-type]
                outcome = world.advance(p_plan, e_plan)
                if progress is not None and world.step % progress_every == 0:
                    P, E = world.pursuers, world.evaders[world.status == IN_GAME]
                    E = world.evaders if len(E) == 0 else E
                    d_c = float(np.sqrt(np.min(((P[:, None, :] - E[None, :, :]) ** 2).sum(axis=2))))
                    d_e = world.truth.encirclement_distance
                    progress(f"step {world.step:5d}  t = {world.time:6.1f} s  d_c = {d_c:6.2f} m  d_e = {d_e:6.2f} m")
        except KeyboardInterrupt:
            outcome = "stopped"
        finally:
            self.status.write(String(status_line(outcome, world.step, world.status if world.several else None)))
            # Best effort: the launcher reaps the nodes anyway.
            with contextlib.suppress(Exception):
                self.status.wait_for_acks(duration(seconds=1))
        wall = time.perf_counter() - start
        traj = world.trajectory({"runtime": "ros", "names": self.names})
        metrics = compute_metrics(traj, world.scene.obstacles)  # planner_ms_per_step: NaN, planned elsewhere
        stats = world.solver_stats()
        if stats is not None:
            metrics = dataclasses.replace(metrics, **stats.summary())
        return WorldResult(traj, metrics, outcome, latencies[: world.step], wall)


def _unsigned(handle: int) -> int:
    """An instance handle as sample_info gives it (cyclonedds' matched-endpoint lists give
    the same 64 bits as a signed integer)."""
    return handle % 2**64


def _signed(handle: int) -> int:
    return handle - 2**64 if handle >= 2**63 else handle


def side_plan(rows: list[StepPlan], capacity: int) -> Plan:
    """One side's :class:`~encircle.core.Plan` from its robots' StepPlan rows, in robot order:
    the phase and box (with several evaders also each group's, ``phases`` and ``boxes``)
    of the first row not ``searching`` (with global information every robot of a side
    plans them alike; under limited sensing, as :class:`~encircle.sim.side.Side` takes
    them from the first pursuer that knows of an evader), and each row's ``target``
    (the assignment)."""
    k = len(rows)
    K = max([capacity, *(len(r.safe) for r in rows)])
    goals = np.array([(r.goal.x, r.goal.y) for r in rows], dtype=np.float64).reshape(k, 2)
    safe = np.zeros((k, 2, K))
    safe_k = np.zeros(k, dtype=np.int64)
    for i, r in enumerate(rows):
        m = len(r.safe)
        safe[i, 0, :m] = [v.x for v in r.safe]
        safe[i, 1, :m] = [v.y for v in r.safe]
        safe_k[i] = m
    lead = next((r for r in rows if not r.searching), rows[0])
    info: dict = {"phase": int(lead.phase)}
    box = np.asarray(lead.box, dtype=np.float64)
    if np.isfinite(box).all():
        info["box"] = box
    if any(r.target >= 0 for r in rows):  # several evaders: who chases whom
        info["assignment"] = np.array([r.target for r in rows], dtype=np.int16)
    if len(lead.phases):  # several evaders: each group's phase and box
        info["phases"] = np.asarray(lead.phases, dtype=np.int8)
        info["boxes"] = np.asarray(lead.boxes, dtype=np.float64).reshape(-1, 4)
    return Plan(goals, safe, safe_k, info=info)


#: What ``rt/encircle/status`` calls each evader's state (sim.outcomes' IN_GAME, CAPTURED, ESCAPED).
EVADER_STATES = ("in-game", "captured", "escaped")


def status_line(outcome: str, step: int, status: np.ndarray | None = None) -> str:
    """``done <outcome> <step>``, then each evader's :data:`EVADER_STATES` comma-separated
    when ``status`` (m,) is given (several evaders)."""
    line = f"done {outcome} {step}"
    if status is None:
        return line
    return f"{line} {','.join(EVADER_STATES[int(s)] for s in status)}"


#: RGBA of an evader's marker by its state.
_EVADER_COLOURS = ((0.9, 0.2, 0.2, 1.0), (0.5, 0.5, 0.5, 1.0), (1.0, 0.6, 0.0, 1.0))


def scene_markers(
    t: float,
    scenario: Scenario,
    pursuers: np.ndarray,
    box=None,
    evaders: np.ndarray | None = None,
    status: np.ndarray | None = None,
    frame_id: str = "world",
):
    """The MarkerArray of the scene at time ``t`` [s]: box E ``box`` (4,) [m] when there is
    one (with several evaders each group's, (m, 4), NaN rows skipped), the hull of
    ``pursuers`` (n, 2) [m], every obstacle, and each of ``evaders``
    (m, 2) [m] as a sphere of its radius, coloured by its ``status`` (m,) (red in the
    game, grey captured, orange escaped; :mod:`.markers`)."""
    from ..geometry.polygon import convex_hull
    from .markers import MarkerArray, delete_all, outline_marker, sphere_marker

    markers = [delete_all(t, frame_id)]
    for i, row in enumerate(np.empty((0, 4)) if box is None else np.atleast_2d(box)):
        if np.isfinite(row).all():
            x0, y0, x1, y1 = (float(b) for b in row)
            corners = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]
            markers.append(outline_marker(t, "box", i, corners, (1.0, 0.6, 0.0, 1.0), frame_id=frame_id))
    if pursuers.shape[0] >= 3:
        hull = pursuers[convex_hull(pursuers)]
        markers.append(outline_marker(t, "hull", 0, hull, (0.2, 0.7, 0.2, 1.0), frame_id=frame_id))
    for i, obstacle in enumerate(scenario.obstacles):
        markers.append(outline_marker(t, "obstacle", i, obstacle, (0.4, 0.4, 0.4, 1.0), frame_id=frame_id))
    if evaders is not None:
        states = np.zeros(len(evaders), dtype=np.int8) if status is None else status
        for k, (e, radius) in enumerate(zip(evaders, scenario.evader.radii)):
            colour = _EVADER_COLOURS[int(states[k])]
            markers.append(sphere_marker(t, "evader", k, e, 2 * float(radius), colour, frame_id))
    return MarkerArray(markers)
