"""The runtime with several evaders and under a sensing key, without processes: each
robot plans alone (one node per evader, a pursuer on its own View), its row crosses the
wire as a StepPlan, the world's GameState crosses it the other way, and the World
executes the rows — `encircle run`, bit for bit. One short run with real processes on
loopback DDS checks the same through `encircle ros run`'s launcher."""

import dataclasses
import random

import numpy as np
import pytest

from _programs import require_module

require_module("cyclonedds", "the ROS 2 runtime speaks DDS through it")

import encircle
from encircle.errors import InputError
from encircle.ros import messages as msg
from encircle.ros.planner import RobotPlanner
from encircle.ros.world import scene_markers, side_plan, status_line
from encircle.sim.loop import World
from encircle.sim.planning import team_strategy
from encircle.strategies.base import Strategy


def _planners(sc, seed, pursuers=None, evader=None):
    n, m = sc.pursuers.size, sc.evader.size
    out = [RobotPlanner(sc, i, team_strategy(pursuers, sc.pursuers, "pursuer"), seed) for i in range(n)]
    return out + [RobotPlanner(sc, n + k, team_strategy(evader, sc.evader, "evader"), seed) for k in range(m)]


def _over_the_wire(sc, seed, pursuers=None, evader=None):
    """The world process's loop in one process: poses out, each robot's plan back as the
    bytes of a StepPlan, the GameState as the bytes the nodes read."""
    n = sc.pursuers.size
    planners = _planners(sc, seed, pursuers, evader)
    world = World(sc, seed=seed)
    searched = 0
    while world.outcome == "running":
        seen = world.observe()
        X = np.vstack([seen.pursuers, seen.evader[None, :] if seen.evaders is None else seen.evaders])
        wire = msg.GameState.deserialize(msg.game_state(world.time, world.status, world.evader_radii).serialize())
        rows = []
        for planner in planners:
            c = planner.command(world.step, X, game=msg.game_of(wire))
            searched += c.searching
            sent = msg.step_plan(world.time, c.goal, c.safe, c.phase, c.box, c.tightened, c.searching, c.target,
                                 c.phases, c.boxes)
            rows.append(msg.StepPlan.deserialize(sent.serialize()))
        K = world.scene.max_vertices
        world.advance(side_plan(rows[:n], K), side_plan(rows[n:], K))
    return world.trajectory(), searched


#: Bounded sensing noise with its declared bound, a one-step delay and actuation noise.
UNCERTAINTY = {"position_noise": 0.02, "noise_bound": 0.04, "delay": 1, "actuation_noise": 0.005,
               "actuation_bound": 0.01, "error_bound": 0.16}


@pytest.mark.parametrize(
    "scenario, seed, options, max_time, evader, changes",
    [
        ("multi-fig5", 1, {}, 3.0, None, {}),
        ("multi", 0, {"sensing_range": 2.0}, 6.0, None, {}),
        ("multi-fig5", 3, {"sensing_range": 3.0, "communication": "multi-hop"}, 5.0, "random-walk", {}),
        ("fig5", 2, {"sensing_range": 4.0, "communication": "neighbours"}, 4.0, "flee-nearest", {}),
        ("fig5", 2, {"sensing_range": 4.0}, 2.0, None, {"dynamics": "triple"}),
        ("multi-fig5", 1, {}, 2.0, None, {"dynamics": "triple"}),
        ("multi-fig5", 1, {"sensing_range": 4.0}, 3.0, None, {"dynamics": "unicycle"}),
        ("multi-fig5", 1, {"sensing_range": 4.0}, 3.0, None, {"uncertainty": UNCERTAINTY}),
    ],
    ids=["several", "several-sensing", "several-sensing-random-walk", "sensing", "sensing-triple", "several-triple",
         "several-sensing-unicycle", "several-sensing-uncertainty"],
)
def test_rows_over_the_wire_replay_encircle_run(scenario, seed, options, max_time, evader, changes):
    from encircle.world.uncertainty import uncertainty_from_dict

    if "uncertainty" in changes:
        changes = changes | {"uncertainty": uncertainty_from_dict(changes["uncertainty"])}
    sc = dataclasses.replace(encircle.load_scenario(scenario, seed=seed, **options), max_time=max_time, **changes)
    ref = encircle.simulate(sc, seed=seed, evader=evader).trajectory
    got, searched = _over_the_wire(sc, seed, evader=evader)
    assert got.steps == ref.steps
    np.testing.assert_array_equal(got.pursuers, ref.pursuers)
    np.testing.assert_array_equal(got.evader, ref.evader)
    np.testing.assert_array_equal(got.phase, ref.phase)
    np.testing.assert_array_equal(got.box, ref.box)
    if sc.evader.size > 1:
        np.testing.assert_array_equal(got.evaders, ref.evaders)
        np.testing.assert_array_equal(got.evader_status, ref.evader_status)
        np.testing.assert_array_equal(got.assignment, ref.assignment)
        np.testing.assert_array_equal(got.group_phase, ref.group_phase)
        np.testing.assert_array_equal(got.group_box, ref.group_box)
    if "sensing_range" in options and scenario == "multi":
        assert searched > 0  # the search rule planned some rows: the lead is not always pursuer 0


def test_a_pursuer_node_plans_on_what_its_robot_senses_only():
    """Without communication, pursuer 4's command does not change when the evaders, out
    of its range, move (still out of it; with every position known it does); it changes
    when one comes into range."""
    sc = encircle.load_scenario("multi", seed=0, sensing_range=3.0, communication="none")
    n = sc.pursuers.size
    X = np.vstack([sc.pursuers.positions, sc.evader.positions])
    moved = X.copy()
    moved[n:] += [[0.5, 0.0], [0.0, 0.5]]
    assert np.hypot(*(np.vstack([X[n:], moved[n:]]) - X[4]).T).min() > 3.0 + 1.0

    def command(positions, scenario=sc):
        return RobotPlanner(scenario, 4, team_strategy(None, scenario.pursuers, "pursuer"), 0).command(0, positions)

    a, b = command(X), command(moved)
    np.testing.assert_array_equal(a.goal, b.goal)
    np.testing.assert_array_equal(a.safe, b.safe)
    every = encircle.load_scenario("multi", seed=0)  # global information: the same move matters
    assert not np.array_equal(command(X, every).goal, command(moved, every).goal)
    near = X.copy()
    near[n] = X[4] + np.array([0.0, 1.2])  # evader 0 within range: now it knows of it
    assert not np.array_equal(command(near).goal, a.goal)


class _Blind(Strategy):
    """A stand-in for a strategy that needs every position (as the trained policy)."""

    name = "blind-test"
    side = "evader"
    limited_sensing = False


def test_a_strategy_that_needs_every_position_is_refused_under_sensing_as_in_encircle_run():
    sc = encircle.load_scenario("fig5", seed=0, sensing_range=4.0)
    with pytest.raises(InputError, match="sensing key"):
        RobotPlanner(sc, sc.pursuers.size, _Blind(), 0)


def test_every_evader_has_a_robot_name_and_a_state_on_the_status_topic():
    from encircle.ros.fleet import robot_ros_names

    sc = encircle.load_scenario("multi-fig5", seed=0, evaders=3)
    names = robot_ros_names(sc)
    assert names[-3:] == ["evader_0", "evader_1", "evader_2"] and len(names) == sc.pursuers.size + 3
    with pytest.raises(ValueError, match="8 pursuers, then the 3 evaders"):
        robot_ros_names(sc, names[:-1])
    assert status_line("escaped", 40, np.array([1, 2, 0])) == "done escaped 40 captured,escaped,in-game"
    assert status_line("captured", 40) == "done captured 40"


def test_ros_run_with_several_evaders_and_sensing_gives_encircle_runs_rows():
    """Real processes on loopback: two evader nodes, four pursuer nodes planning on their
    own views, and the world process; the trajectory equals `encircle run`'s."""
    from encircle.ros.launch import run_runtime

    sc = encircle.load_scenario("multi-fig5", seed=1, pursuers=4, evaders=2, obstacles=4, sensing_range=3.0)
    ref = encircle.simulate(sc, seed=1, max_time=1.5)
    got = run_runtime(sc, seed=1, domain=random.randrange(100, 230), max_time=1.5, pose_timeout=float("inf"),
                      timeout=170, progress=None)
    traj = got.trajectory
    assert got.outcome == ref.metrics.outcome and traj.steps == ref.trajectory.steps == 15
    np.testing.assert_array_equal(traj.pursuers, ref.trajectory.pursuers)
    np.testing.assert_array_equal(traj.evaders, ref.trajectory.evaders)
    np.testing.assert_array_equal(traj.evader_status, ref.trajectory.evader_status)
    np.testing.assert_array_equal(traj.assignment, ref.trajectory.assignment)
    np.testing.assert_array_equal(traj.group_box, ref.trajectory.group_box)
    assert got.latency["samples"] == 6 * traj.steps
    said = "stopping: done timeout 15 in-game,in-game"  # the world's status line names each evader's state
    assert all(said in got.logs[name] for name in ("pursuer_0", "evader_1")), got.logs


def test_the_worlds_markers_draw_every_evader_and_every_groups_box():
    from encircle.ros.markers import MarkerArray

    sc = encircle.load_scenario("multi", seed=0)
    boxes = np.array([[4.0, 14.0, 6.0, 16.0], [np.nan] * 4])  # evader 1's group has no box
    scene = scene_markers(1.0, sc, sc.pursuers.positions, boxes, sc.evader.positions, np.array([1, 0]))
    drawn = MarkerArray.deserialize(scene.serialize()).markers
    spheres = [m for m in drawn if m.ns == "evader"]
    assert [m.id for m in spheres] == [0, 1]
    assert [(m.pose.position.x, m.pose.position.y) for m in spheres] == [tuple(p) for p in sc.evader.positions]
    assert spheres[0].color.r == pytest.approx(0.5) and spheres[1].color.r == pytest.approx(0.9)  # captured, in game
    assert [m.id for m in drawn if m.ns == "box"] == [0]
