"""encircle's vector environment and batched engine beside VMAS and JaxMARL (issue 23, item 6).

All contenders run in this one process, interleaved: each round runs every contender
once, for about ``--seconds`` of steps each, in an order that rotates from round to
round, so a change of the machine's load hits them all alike. The figure of each is
the median over ``--rounds`` rounds, after one untimed warm-up (compiling, jit).

    python benchmarks/peers.py                            # B = 64 and 1024, 3 rounds
    python benchmarks/peers.py --num-envs 64 1024 8192 --rounds 5
    python benchmarks/peers.py --threads 2                # every contender on 2 threads

Contenders (a peer that is not installed is skipped with the reason: ``pip install -e
".[peers]"`` installs both):

- ``vector env``: ``gymnasium.make_vec("encircle.envs:encircle/Evader-v0", num_envs=B,
  scenario="fig5")`` with its defaults, random actions, next-step autoreset (each reset
  builds that episode's fig5 layout); and, when the defaults do not pick the compiled
  backend, the same with ``EnvConfig(safe_actions=True)``, which does.
- ``run_batch``: :func:`encircle.batch.run_batch` of B fig5 trials (OA-ECBVC against the
  voronoi-centroid evader, nobody learning), each run to capture, escape or
  ``--max-time``; one call per round; building the scenarios is not timed.
- ``VMAS simple_tag``: ``vmas.make_env("simple_tag", num_envs=B, device="cpu")``, torch
  on ``--threads`` threads, random continuous actions, ``max_steps=25`` (MPE's horizon),
  every finished batch reset.
- ``JaxMARL simple_tag``: ``jaxmarl.make("MPE_simple_tag_v3")`` with continuous
  actions, ``jax.jit(jax.vmap(step))`` (random actions drawn inside it, autoreset inside
  ``env.step`` after its 25 steps), observations and rewards returned and waited for
  (``block_until_ready``) at every step, as a learner would read them.

The peers play with 4 adversaries and 1 good agent, like encircle's 4 pursuers and 1
evader, among their 2 circular landmarks. Env-steps/s count every sub-environment's
step; agent-steps/s multiply by the agents simulated in each (5 everywhere). What one
step computes on each side is printed below the first table. All contenders use ``--threads``
threads (default 1: numba's ``set_threads``, ``torch.set_num_threads``, and XLA's
single-threaded CPU flags set before jax is imported).
"""

from __future__ import annotations

import argparse
import contextlib
import os
import statistics
import sys
import time
from collections.abc import Callable

import numpy as np

TEAM = {"num_adversaries": 4, "num_good_agents": 1}
LANDMARKS = 2
HORIZON = 25  # MPE's episode length (JaxMARL's MAX_STEPS); VMAS gets it as max_steps


@contextlib.contextmanager
def _silenced():
    """Standard output of this process (file descriptor 1) to /dev/null inside the block."""
    sys.stdout.flush()
    kept = os.dup(1)
    null = os.open(os.devnull, os.O_WRONLY)
    os.dup2(null, 1)
    try:
        yield
    finally:
        sys.stdout.flush()
        os.dup2(kept, 1)
        os.close(kept)
        os.close(null)


class Skip(Exception):
    """A contender that cannot run here; the message says why."""


class Contender:
    """One simulator at one B: ``setup`` builds it (untimed), ``run(seconds)`` steps it
    for about that long and returns (env-steps, wall seconds)."""

    name = ""
    agents = 5

    def describe(self) -> str:
        raise NotImplementedError

    def run(self, seconds: float) -> tuple[int, float]:
        raise NotImplementedError


def _stepped(step: Callable[[], None], num_envs: int, seconds: float) -> tuple[int, float]:
    """Call ``step`` (one step of every sub-environment) until ``seconds`` passed, at least twice."""
    calls = 0
    t0 = time.perf_counter()
    while calls < 2 or time.perf_counter() - t0 < seconds:
        step()
        calls += 1
    return calls * num_envs, time.perf_counter() - t0


class VectorEnv(Contender):
    def __init__(self, num_envs: int, safe_actions: bool) -> None:
        import gymnasium

        from encircle.envs import EnvConfig

        kwargs = {"config": EnvConfig(safe_actions=True)} if safe_actions else {}
        self.env = gymnasium.make_vec("encircle.envs:encircle/Evader-v0", num_envs=num_envs, scenario="fig5", **kwargs)
        self.safe_actions = safe_actions
        self.backend = type(self.env.vector.backend).__name__
        self.name = f"vector env ({'safe_actions=True' if safe_actions else 'make_vec defaults'}; {self.backend})"
        self.num_envs = num_envs
        self.rng = np.random.default_rng(0)
        space = self.env.action_space
        self.low, self.high = space.low, space.high
        self.env.reset(seed=0)

    def compiled(self) -> bool:
        return self.backend == "BatchBackend"

    def step(self) -> None:
        self.env.step(self.rng.uniform(self.low, self.high).astype(np.float32))

    def run(self, seconds: float) -> tuple[int, float]:
        return _stepped(self.step, self.num_envs, seconds)

    def describe(self) -> str:
        obs = self.env.single_observation_space.shape[0]
        move = "projected into its safe polygon" if self.safe_actions else "rejected if it would collide"
        return (
            f"fig5: 4 pursuers planned by OA-ECBVC (cells clipped by 16 random convex polygons, the arena and "
            f"each other) and the learning evader (a random velocity, {move}); single integrator, Δt = 0.1 s, "
            f"collision-free by construction; capture / escape checks, reward, one {obs}-value observation; "
            f"autoreset builds a new fig5 layout"
        )


class RunBatch(Contender):
    name = "run_batch (whole trials)"

    def __init__(self, num_envs: int, max_time: float, threads: int) -> None:
        import encircle
        from encircle.batch import BatchTrial

        self.trials = [
            BatchTrial(encircle.load_scenario("fig5", seed=s), s, max_time=max_time) for s in range(num_envs)
        ]
        self.threads = threads
        self.max_time = max_time

    def run(self, seconds: float) -> tuple[int, float]:
        from encircle.batch import run_batch

        result = run_batch(self.trials, threads=self.threads)
        return int(result.steps.sum()), result.wall_time_s

    def describe(self) -> str:
        return (
            "the vector env's game with every robot scripted (OA-ECBVC against the voronoi-centroid evader's "
            f"own cell), no observations or rewards; each trial to capture, escape or {self.max_time:g} s"
        )


class Vmas(Contender):
    name = "VMAS simple_tag (torch CPU)"

    def __init__(self, num_envs: int) -> None:
        try:
            import torch
            import vmas
        except ImportError as e:
            raise Skip(f"not installed ({e.name}); pip install -e '.[peers]'") from e
        self.torch = torch
        self.env = vmas.make_env(
            "simple_tag", num_envs=num_envs, device="cpu", continuous_actions=True,
            max_steps=HORIZON, seed=0, num_landmarks=LANDMARKS, **TEAM,
        )  # fmt: skip
        self.env.reset()
        self.num_envs = num_envs
        self.generator = torch.Generator().manual_seed(0)
        self.shapes = [(num_envs, self.env.get_agent_action_size(a)) for a in self.env.agents]
        self.ranges = [float(a.u_range) for a in self.env.agents]
        self.agents = len(self.env.agents)
        self.obs_sizes = sorted({int(o.shape[-1]) for o in self.env.reset()})

    def step(self) -> None:
        torch = self.torch
        actions = [
            (torch.rand(shape, generator=self.generator) * 2.0 - 1.0) * r for shape, r in zip(self.shapes, self.ranges)
        ]
        _, _, dones, _ = self.env.step(actions)
        if bool(dones.all()):
            self.env.reset()
        elif bool(dones.any()):
            for i in torch.nonzero(dones).flatten().tolist():
                self.env.reset_at(i)

    def run(self, seconds: float) -> tuple[int, float]:
        with self.torch.no_grad():
            return _stepped(self.step, self.num_envs, seconds)

    def describe(self) -> str:
        sizes = "/".join(str(s) for s in self.obs_sizes)
        return (
            f"{self.agents} disc agents (4 adversaries, 1 good), {LANDMARKS} disc landmarks; force-based physics, "
            f"10 substeps of soft contact forces between every pair of entities, bounds; reward; "
            f"observations of {sizes} values per agent; reset after {HORIZON} steps"
        )


class JaxMarl(Contender):
    name = "JaxMARL simple_tag (jit + vmap)"

    def __init__(self, num_envs: int) -> None:
        try:
            with _silenced():  # jaxmarl prints while importing
                import jax
                import jaxmarl
        except ImportError as e:
            raise Skip(f"not installed ({e.name}); pip install -e '.[peers]'") from e
        self.jax = jax
        env = jaxmarl.make("MPE_simple_tag_v3", num_obs=LANDMARKS, action_type="Continuous", **TEAM)
        agents = env.agents
        self.agents = len(agents)

        def one_step(key, state):
            key, act_key, step_key = jax.random.split(key, 3)
            keys = jax.random.split(act_key, len(agents))
            actions = {a: jax.random.uniform(k, env.action_space(a).shape) for a, k in zip(agents, keys)}
            obs, state, rewards, dones, _ = env.step(step_key, state, actions)
            return key, state, obs, rewards, dones

        self.step_fn = jax.jit(jax.vmap(one_step))
        self.keys = jax.random.split(jax.random.PRNGKey(0), num_envs)
        obs, self.state = jax.jit(jax.vmap(env.reset))(self.keys)
        self.obs_sizes = sorted({int(o.shape[-1]) for o in obs.values()})
        self.num_envs = num_envs
        self.step()  # jit

    def step(self) -> None:
        self.keys, self.state, obs, rewards, dones = self.step_fn(self.keys, self.state)
        self.jax.block_until_ready((obs, rewards, dones))

    def run(self, seconds: float) -> tuple[int, float]:
        return _stepped(self.step, self.num_envs, seconds)

    def describe(self) -> str:
        sizes = "/".join(str(s) for s in self.obs_sizes)
        return (
            f"{self.agents} disc agents (4 adversaries, 1 good), {LANDMARKS} disc landmarks; one Euler step of "
            f"force-based physics with soft contact forces between every pair of entities; reward; "
            f"observations of {sizes} values per agent; autoreset inside the step after {HORIZON} steps"
        )


def contenders(num_envs: int, args: argparse.Namespace) -> tuple[list[Contender], list[str]]:
    """The contenders that could be built at ``num_envs``, and a skip line for each that could not."""
    built: list[Contender] = []
    skipped: list[str] = []

    def add(name: str, make: Callable[[], Contender]) -> Contender | None:
        try:
            c = make()
        except Skip as e:
            skipped.append(f"  skipped {name}: {e}")
            return None
        except Exception as e:  # a peer's API moved: say so, run the others
            skipped.append(f"  skipped {name}: {type(e).__name__}: {e}")
            return None
        built.append(c)
        return c

    default = add("vector env (make_vec defaults)", lambda: VectorEnv(num_envs, safe_actions=False))
    if not (isinstance(default, VectorEnv) and default.compiled()):
        add("vector env (safe_actions=True)", lambda: VectorEnv(num_envs, safe_actions=True))
    add("run_batch", lambda: RunBatch(num_envs, args.max_time, args.threads))
    if not args.no_peers:
        add("VMAS simple_tag", lambda: Vmas(num_envs))
        add("JaxMARL simple_tag", lambda: JaxMarl(num_envs))
    return built, skipped


def measure(num_envs: int, args: argparse.Namespace, describe: bool) -> None:
    t0 = time.perf_counter()
    built, skipped = contenders(num_envs, args)
    print(f"B = {num_envs}: built in {time.perf_counter() - t0:.1f} s (not timed)", flush=True)
    for c in built:
        c.run(0.0)  # warm-up: compile, load, first resets
    rates: dict[str, list[float]] = {c.name: [] for c in built}
    for r in range(args.rounds):
        shift = r % len(built)
        for c in built[shift:] + built[:shift]:
            steps, seconds = c.run(args.seconds)
            rates[c.name].append(steps / seconds)
    medians = {c.name: statistics.median(rates[c.name]) for c in built}
    peers = [c for c in built if isinstance(c, (Vmas, JaxMarl))]
    header = f"  {'contender':48s} {'env-steps/s':>12s} {'agent-steps/s':>14s}"
    print(header + "".join(f" {'× ' + p.name.split()[0]:>9s}" for p in peers))
    for c in built:
        rate = medians[c.name]
        ratios = "".join(f" {rate / medians[p.name]:9.2f}" for p in peers)
        print(f"  {c.name:48s} {rate:12,.0f} {rate * c.agents:14,.0f}{ratios}")
    for line in skipped:
        print(line)
    if describe:
        print("  what one step computes:")
        for c in built:
            print(f"    {c.name}: {c.describe()}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--num-envs", type=int, nargs="+", default=[64, 1024], help="B, each measured in turn")
    parser.add_argument("--rounds", type=int, default=3, help="interleaved rounds; the median is reported")
    parser.add_argument("--seconds", type=float, default=1.0, help="time of each contender in each round [s]")
    parser.add_argument("--threads", type=int, default=1, help="threads of every contender")
    parser.add_argument("--max-time", type=float, default=10.0, help="run_batch: each trial's simulated time [s]")
    parser.add_argument("--no-peers", action="store_true", help="encircle's contenders only")
    args = parser.parse_args()
    if args.threads < 1 or args.rounds < 1 or any(b < 1 for b in args.num_envs):
        parser.error("--threads, --rounds and --num-envs take positive integers")
    os.environ["XLA_FLAGS"] = (
        os.environ.get("XLA_FLAGS", "")
        + (" --xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1" if args.threads == 1 else "")
    ).strip()
    from encircle.batch import set_threads

    set_threads(args.threads)
    with contextlib.suppress(ImportError):
        import torch

        torch.set_num_threads(args.threads)
    one, five, fifteen = os.getloadavg()
    print(
        f"load average {one:.2f} {five:.2f} {fifteen:.2f} on {os.cpu_count()} cores; {args.threads} thread(s) each; "
        f"median of {args.rounds} interleaved rounds of ~{args.seconds:g} s; python {sys.version.split()[0]}"
    )
    for i, num_envs in enumerate(args.num_envs):
        measure(num_envs, args, describe=i == 0)
    one, five, fifteen = os.getloadavg()
    print(f"load average {one:.2f} {five:.2f} {fifteen:.2f} at the end")


if __name__ == "__main__":
    main()
