"""Start the whole decentralised runtime on loopback: one world process and one planner
process per robot (``encircle ros run``).

Every process gets a loopback-only DDS configuration (:func:`.messages.loopback_config`;
``loopback=False`` keeps the environment's, so a stock ROS 2 system on the network sees
the run) and the same domain id. The scenario is resolved once and handed to every
process as a JSON scenario file, so all of them plan on the same obstacles. Children are
always reaped: on return, on error and on Ctrl-C they are terminated, then killed.

Start-up. The launcher first compiles (or, after the first run, loads) the numba kernels
itself, so that every child loads them from the same on-disk cache (numba's, next to the
sources or in ``NUMBA_CACHE_DIR``, which the children inherit) instead of compiling them
nine times over; it says what it waits for — the kernels, the processes, discovery — and
how long it took from the call to the first step (:attr:`RuntimeResult.startup_time`).
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..errors import InputError
from ..sim.trajectory import load_trajectory
from ..text import input_json
from ..world.scenario import Scenario
from .messages import loopback_config
from .node import terminate_as_interrupt

__all__ = ["RuntimeResult", "run_runtime", "spawn_command"]


@dataclass(frozen=True, eq=False)
class RuntimeResult:
    """What the world process reported: outcome, metrics, latencies [ms], trajectory."""

    outcome: str
    steps: int
    metrics: dict[str, Any]
    latency: dict[str, float]
    trajectory: Any
    wall_time: float
    logs: dict[str, str] = field(default_factory=dict)
    startup_time: float = float("nan")  # [s] from the call to the first step
    cycle_ms_per_step: float = float("nan")  # [ms] the world's wall time per lock-step step


def spawn_command(*args: str) -> list[str]:
    """The argv that runs ``encircle ros ARGS...`` with this interpreter."""
    return [sys.executable, "-m", "encircle.ros", *args]


def _param_args(params: dict[str, Any] | None) -> list[str]:
    out: list[str] = []
    for k, v in (params or {}).items():
        out += ["--param", f"{k}={json.dumps(v)}"]
    return out


def _reap(procs: list[subprocess.Popen], grace: float = 3.0) -> None:
    for p in procs:
        if p.poll() is None:
            p.terminate()
    deadline = time.monotonic() + grace
    for p in procs:
        try:
            p.wait(timeout=max(deadline - time.monotonic(), 0.1))
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()


def run_runtime(
    scenario: Scenario,
    *,
    seed: int = 0,
    pursuers: str | None = None,
    evader: str | None = None,
    pursuer_params: dict[str, Any] | None = None,
    evader_params: dict[str, Any] | None = None,
    domain: int = 0,
    pose_timeout: float = 0.1,
    delay_steps: dict[str, int] | None = None,
    drop: dict[str, float] | None = None,
    max_time: float | None = None,
    timeout: float = 600.0,
    progress: Callable[[str], None] | None = print,
    progress_every: int = 50,
    save: str | Path | None = None,
    loopback: bool = True,
    keep_inside: bool = False,
) -> RuntimeResult:
    """Run ``scenario`` with separate processes on loopback and return the world's report.

    The scenario's ``dynamics``, ``uncertainty`` and ``mpc`` settings apply as in
    :func:`encircle.simulate` (set them with ``dataclasses.replace``); ``seed`` seeds the
    strategies and the uncertainty models as there.
    delay_steps, drop : per robot name (``pursuer_2``, ``evader_0``), the node's own-pose
    messages are published that many steps late / dropped with that probability.
    timeout : wall-clock limit [s] for the whole run.
    loopback : confine DDS to the loopback interface (else the environment's configuration).
    keep_inside : the pursuers' nodes keep them inside the world box (the run then
        differs from :func:`encircle.simulate` wherever that box binds).
    """
    started = time.time()
    say = progress or (lambda line: None)
    from .fleet import robot_ros_names

    names = robot_ros_names(scenario)
    for what, faults in (("delay", delay_steps), ("drop", drop)):
        for name in faults or {}:
            if name not in names:
                raise InputError(f"--{what} {name}: no such robot; robots are {', '.join(names)}")
    if not 0 <= domain <= 232:
        raise InputError(f"--domain: expected 0..232, got {domain}")
    env = dict(os.environ)
    if loopback:
        env["CYCLONEDDS_URI"] = loopback_config(max_participants=len(names) + 8)
    say("loading the compiled kernels (a first run compiles them, about a minute) ...")
    t_warm = time.perf_counter()
    cache = _warm_kernels(scenario)
    say(f"kernels ready in {time.perf_counter() - t_warm:.1f} s (cache {cache}); starting {len(names) + 1} processes")
    with terminate_as_interrupt(), tempfile.TemporaryDirectory(prefix="encircle-ros-") as tmp:
        tmp_path = Path(tmp)
        sc_file = tmp_path / "scenario.json"
        sc_file.write_text(json.dumps(scenario.to_dict()))
        result_file = tmp_path / "result.json"
        traj_file = Path(save) if save else tmp_path / "trajectory.npz"
        common = [str(sc_file), "--domain", str(domain)]
        world_cmd = spawn_command(
            "world",
            *common,
            "--seed",
            str(seed),
            "--result",
            str(result_file),
            "--save",
            str(traj_file),
            "--progress-every",
            str(progress_every),
            "--startup-timeout",
            repr(timeout),
        )
        if max_time is not None:
            world_cmd += ["--max-time", repr(max_time)]
        procs: list[subprocess.Popen] = []
        logs: dict[str, Path] = {}
        try:
            world_log = tmp_path / "world.err"
            logs["world"] = world_log
            world = subprocess.Popen(
                world_cmd, env=env, stdout=subprocess.PIPE, stderr=world_log.open("w"), text=True, bufsize=1
            )
            procs.append(world)
            for i, name in enumerate(names):
                cmd = spawn_command(
                    "node", *common, "--robot", name, "--seed", str(seed), "--pose-timeout", repr(pose_timeout)
                )
                cmd += ["--idle-timeout", repr(timeout)]  # orphans end themselves
                cmd += [] if keep_inside else ["--no-keep-inside"]  # as encircle run
                if i < scenario.pursuers.size:
                    cmd += (["--pursuers", pursuers] if pursuers else []) + _param_args(pursuer_params)
                else:
                    cmd += (["--evader", evader] if evader else []) + _param_args(evader_params)
                if delay_steps and name in delay_steps:
                    cmd += ["--delay-steps", str(int(delay_steps[name]))]
                if drop and name in drop:
                    cmd += ["--drop", repr(float(drop[name])), "--fault-seed", str(seed)]
                logs[name] = tmp_path / f"{name}.err"
                procs.append(subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=logs[name].open("w")))
            deadline = time.monotonic() + timeout
            assert world.stdout is not None
            os.set_blocking(world.stdout.fileno(), False)
            while world.poll() is None:
                if time.monotonic() > deadline:
                    raise TimeoutError(f"the runtime did not finish within {timeout:.0f} s")
                for p, name in zip(procs[1:], names):
                    if p.poll() not in (None, 0):
                        raise RuntimeError(f"node {name} exited with status {p.returncode}: {_tail(logs[name])}")
                _forward(world.stdout, progress)
                time.sleep(0.05)
            _forward(world.stdout, progress)
            if world.returncode != 0:
                raise RuntimeError(f"the world process exited with status {world.returncode}: {_tail(world_log)}")
            report = input_json(result_file.read_text())
            traj = load_trajectory(traj_file)
        finally:
            _reap(procs)
            texts = {k: _tail(v, 4000) for k, v in logs.items()}
    return RuntimeResult(
        outcome=report["outcome"],
        steps=report["steps"],
        metrics=report["metrics"],
        latency=report["latency"],
        trajectory=traj,
        wall_time=report["wall_time"],
        logs=texts,
        startup_time=report.get("started_at", math.nan) - started,
        cycle_ms_per_step=report["cycle_ms_per_step"],
    )


def _warm_kernels(scenario: Scenario) -> str:
    """Compile (or load) the numba kernels once here, so the children load them from the
    cache instead of each compiling them at start-up; returns where the cache is."""
    from ..sim.outcomes import event_code
    from ..sim.simulator import simulate

    simulate(scenario, max_time=2 * scenario.dt)
    return str(getattr(getattr(event_code, "_cache", None), "_cache_path", "numba's default"))


def _forward(stream, progress) -> None:
    try:
        text = stream.read()
    except (BlockingIOError, TypeError, ValueError):
        return
    if text and progress is not None:
        for line in text.splitlines():
            progress(line)


def _tail(path: Path, limit: int = 600) -> str:
    try:
        text = path.read_text(errors="replace").strip()
    except OSError:
        return ""
    return text[-limit:]
