"""Latency of the ROS 2 runtime: from the ground-truth pose message of step k to each
robot's command of step k (median, p95), with every process on loopback DDS.

    python benchmarks/ros_latency.py                    # forest, 7 pursuers + evader
    python benchmarks/ros_latency.py tunnel --dynamics unicycle
    python benchmarks/ros_latency.py fig5 --pose-timeout inf

The world process timestamps the poses it publishes and every command it receives;
a latency covers the robot's localisation message, the republished pose reaching its
teammates, its planner and its cmd_vel reaching the world. For reference it also prints
the in-process planning time of one robot (``RobotPlanner.command``) on the same scene,
so the DDS share is the difference, and the start-up time: from the call to the first
step (compiling or loading the kernels, starting the processes, discovery).
"""

from __future__ import annotations

import argparse
import dataclasses
import random
import statistics
import time

import numpy as np

import encircle
from encircle.ros.launch import run_runtime
from encircle.ros.planner import RobotPlanner
from encircle.strategies.base import make_strategy


def planning_ms(sc, steps: int = 200) -> float:
    planner = RobotPlanner(sc, 0, make_strategy("oa-ecbvc", "pursuer"), 0)
    X = np.vstack([sc.pursuers.positions, sc.evader.positions])
    planner.command(0, X)
    times = []
    for k in range(1, steps):
        t0 = time.perf_counter()
        planner.command(k, X)
        times.append(time.perf_counter() - t0)
    return 1e3 * statistics.median(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenario", nargs="?", default="forest")
    ap.add_argument("--pose-timeout", type=float, default=float("inf"))
    ap.add_argument("--domain", type=int, default=None)
    ap.add_argument("--dynamics", choices=["single", "triple", "unicycle"], default=None)
    args = ap.parse_args()
    sc = encircle.load_scenario(args.scenario)
    if args.dynamics:
        sc = dataclasses.replace(sc, dynamics=args.dynamics)
    domain = args.domain if args.domain is not None else random.randrange(100, 230)
    result = run_runtime(sc, domain=domain, pose_timeout=args.pose_timeout, progress=None)
    lat = result.latency
    n = sc.pursuers.size
    print(
        f"{sc.name} ({sc.dynamics}): {n + 2} processes on loopback DDS, {result.outcome} after {result.steps} steps, "
        f"{result.wall_time:.2f} s wall"
    )
    print(f"  start-up: {result.startup_time:.1f} s from the call to the first step")
    print(
        f"  pose -> command latency: median {lat['median_ms']:.2f} ms, p95 {lat['p95_ms']:.2f} ms "
        f"({lat['samples']} commands)"
    )
    print(f"  one robot's planning alone (in process): median {planning_ms(sc):.3f} ms")
    print(f"  lock-step rate: {result.steps / result.wall_time:.0f} steps/s")


if __name__ == "__main__":
    main()
