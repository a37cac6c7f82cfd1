"""Steps per second of the PettingZoo environment: 4 pursuers, 16 obstacles (``fig5``).

    python benchmarks/env_steps.py            # 3 repeats of 2,000 steps per case
    python benchmarks/env_steps.py --steps 500

Cases: every robot learning (random actions: the adapter's own cost, observations for
five agents), the evader learning against OA-ECBVC pursuers (the Gymnasium setting),
and no learners driven through ``PursuitGame`` directly. The reference in the same
process is ``encircle.simulate`` on the same scenes (steps per second of the
centralised loop, no observations). Episodes restart with the next seed when they end.

Then the vector environment (``EvaderVectorEnv``, the evader learning vs OA-ECBVC, random
actions, ``safe_actions=True``, next-step autoreset) at ``num_envs`` 1, 16, 64 and 1024
on both backends: ``games`` (B ``PursuitGame`` objects in turn) and ``batch`` (the
compiled batched engine, :class:`encircle.envs.batched.BatchBackend`), beside the evader
``ParallelEnv`` with the same ``safe_actions=True``. Env-steps per second count every
sub-environment's step (``num_envs`` per ``step`` call); each sub-environment takes at
least 100 steps, through several episodes (every reset builds that episode's scenario,
a new ``fig5`` layout, in Python, on both backends).

    python benchmarks/env_steps.py --num-envs 1 64    # fewer vector cases
    python benchmarks/env_steps.py --threads 1        # the compiled loops on one thread

First, what a user gets: ``gymnasium.make_vec("encircle/Evader-v0", num_envs=B)`` with
the defaults (``safe_actions=False``, next-step autoreset, the backend ``auto`` picks)
on ``fig5`` with 16 obstacles and 4 pursuers, random actions:

    python benchmarks/env_steps.py --make-vec-only --num-envs 1024   # that line alone
"""

from __future__ import annotations

import argparse
import statistics
import time

import gymnasium
import numpy as np

import encircle
from encircle.batch import set_threads
from encircle.envs import EnvConfig, EvaderVectorEnv, parallel_env

CONFIG = EnvConfig(scenario_params={"obstacles": 16})
SAFE = EnvConfig(scenario_params={"obstacles": 16}, safe_actions=True)
ALL = ["pursuer_0", "pursuer_1", "pursuer_2", "pursuer_3", "evader_0"]


def env_rate(learners, steps: int, seed: int, config: EnvConfig = CONFIG) -> float:
    env = parallel_env("fig5", learners, config)
    env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    done, episode = 0, seed
    t0 = time.perf_counter()
    while done < steps:
        if not env.agents:
            episode += 1
            env.reset(seed=episode)
        env.step({a: rng.uniform(-1.0, 1.0, 2) for a in env.agents})
        done += 1
    return steps / (time.perf_counter() - t0)


def _timed(env, num_envs: int, steps: int, seed: int) -> float:
    """Env-steps per second of the vector env over at least ``steps`` env-steps, and at
    least 100 steps of each sub-environment (so every one goes through autoresets)."""
    env.reset(seed=seed)
    env.action_space.seed(seed)
    calls = max(100, -(-steps // num_envs))
    actions = [env.action_space.sample() for _ in range(calls)]
    t0 = time.perf_counter()
    for a in actions:
        env.step(a)
    return calls * num_envs / (time.perf_counter() - t0)


def vector_rate(num_envs: int, steps: int, seed: int, backend: str) -> float:
    """:func:`_timed` of ``EvaderVectorEnv`` with safe actions on ``backend``."""
    return _timed(EvaderVectorEnv(num_envs, "fig5", SAFE, backend=backend), num_envs, steps, seed)


def make_vec_rate(num_envs: int, steps: int, seed: int, threads: int | None = None) -> float:
    """:func:`_timed` of ``make_vec("encircle/Evader-v0")`` with the defaults."""
    extra = {} if threads is None else {"threads": threads}
    env = gymnasium.make_vec("encircle/Evader-v0", num_envs=num_envs, scenario="fig5", config=CONFIG, **extra)
    return _timed(env, num_envs, steps, seed)


def simulate_rate(steps: int, seed: int) -> float:
    done, episode, elapsed = 0, seed, 0.0
    while done < steps:
        sc = encircle.load_scenario("fig5", seed=episode, obstacles=16)
        t0 = time.perf_counter()
        r = encircle.simulate(sc, seed=episode)
        elapsed += time.perf_counter() - t0
        done += r.metrics.steps
        episode += 1
    return done / elapsed


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--num-envs", type=int, nargs="+", default=[1, 16, 64, 1024])
    ap.add_argument("--threads", type=int, default=None, help="threads of the compiled loops (default: every core)")
    ap.add_argument("--make-vec-only", action="store_true", help="only the make_vec line")
    args = ap.parse_args()
    threads = set_threads(args.threads)
    make_vec_rate(4, 20, 0)  # warm-up: compile and load the kernels
    print(f"make_vec('encircle/Evader-v0') defaults, fig5-16, 4 pursuers, random actions; {threads} threads")
    for num_envs in args.num_envs:
        runs = (make_vec_rate(num_envs, args.steps, 100 + r, args.threads) for r in range(args.repeats))
        rate = statistics.median(runs)
        print(f"  {'num_envs=' + str(num_envs):54s} {rate:9.0f} env-steps/s")
    if args.make_vec_only:
        return
    env_rate(ALL, 50, 0)  # warm-up: compile and load the kernels
    simulate_rate(50, 0)
    cases = [
        ("all 5 robots learning (random actions)", ALL),
        ("evader learning vs OA-ECBVC", ["evader_0"]),
        ("pursuer_0 learning", ["pursuer_0"]),
    ]
    ref = statistics.median(simulate_rate(args.steps, 100 + r) for r in range(args.repeats))
    print(f"fig5, 4 pursuers, 16 obstacles; median of {args.repeats} runs of {args.steps} steps; {threads} threads")
    print(f"  {'encircle.simulate (reference)':54s} {ref:9.0f} steps/s")
    for label, learners in cases:
        rate = statistics.median(env_rate(learners, args.steps, 100 + r) for r in range(args.repeats))
        print(f"  {'ParallelEnv: ' + label:54s} {rate:9.0f} steps/s  ({rate / ref:.2f}× simulate)")
    safe = statistics.median(env_rate(["evader_0"], args.steps, 100 + r, SAFE) for r in range(args.repeats))
    label = "ParallelEnv: evader learning, safe_actions=True"
    print(f"  {label:54s} {safe:9.0f} steps/s  ({safe / ref:.2f}× simulate)")
    print("EvaderVectorEnv, evader learning vs OA-ECBVC, safe_actions=True (next-step autoreset)")
    for backend in ("games", "batch"):
        vector_rate(1, 20, 0, backend)  # warm-up: compile and load the kernels
        vector_rate(4, 20, 0, backend)
    for num_envs in args.num_envs:
        for backend in ("games", "batch"):
            rate = statistics.median(vector_rate(num_envs, args.steps, 100 + r, backend) for r in range(args.repeats))
            label = f"num_envs={num_envs}, backend={backend}"
            ratios = f"({rate / safe:.2f}× the ParallelEnv, {rate / ref:.2f}× simulate)"
            print(f"  {label:54s} {rate:9.0f} env-steps/s  {ratios}")


if __name__ == "__main__":
    main()
