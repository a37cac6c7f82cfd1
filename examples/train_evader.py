"""Train an evader with Stable-Baselines3 PPO on the vector environment, against OA-ECBVC.

    pip install torch==2.13.0          # a CPU build first, so the next line keeps it
    pip install -e ".[train]"          # stable-baselines3, torch
    python examples/train_evader.py --timesteps 300000 --plot docs/img/train_evader.png \\
        --json docs/img/train_evader.json
    python examples/train_evader.py --timesteps 400000 --safe-actions \\
        --model src/encircle/recipes/models/evader-open.zip --plot docs/img/train_evader_safe.png \\
        --json docs/img/train_evader_safe.json

The evader learns in :class:`encircle.envs.EvaderVectorEnv` (``--num-envs``
sub-environments, same-step autoreset, normalised actions and observations) against
the ``oa-ecbvc`` pursuers of the ``open`` scenario (``--scenario``, ``--obstacles`` for
``fig5``). Its reward is the environment's (+10 escape, −10 capture, +0.01 a step) plus
the progress shaping in d_c (``--capture-progress``, default 1 per metre: the evader
earns the growth of its distance to the nearest pursuer). Observations are further
standardised by SB3's ``VecNormalize`` (running mean and deviation).

Printed and saved: the escape rate over training (fraction of the episodes ended in
each rollout that were escapes; ``--plot`` PNG, ``--json`` numbers), then the trained
evader (deterministic actions) against each pursuer strategy (``--strategies``) on the
same held-out seeds (``--eval-seeds`` from ``--eval-start``), beside two strategy
evaders on those seeds for reference: ``voronoi-centroid`` (the paper's) and
``gap-seeking``.

``--safe-actions`` trains with ``EnvConfig(safe_actions=True)``: each move projected into
the evader's own cell (as every evader strategy moves) instead of rejecting the colliding
ones. Either way the compiled batch backend runs it (``--backend auto``, the default,
picks it; ``--backend batch`` insists, ``games`` keeps the list of games). ``--model`` saves
the policy and its metadata (``MODEL.json``: the environment's settings and the
``VecNormalize`` statistics), which the ``policy`` evader strategy loads
(``encircle run open --evader policy --param path=MODEL.zip``); trained with
``--safe-actions``, the strategy replays the environment's episodes exactly.

Torch runs on one thread (``--threads``): the machine is shared with the environment.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np

import encircle
from encircle.envs import EnvConfig, EvaderEnv, EvaderVectorEnv, Rewards

STRATEGIES = ["oa-ecbvc", "greedy", "oavc", "sh", "am", "blockade"]
REFERENCE_EVADERS = ["voronoi-centroid", "gap-seeking"]


def make_sb3_vec_env(env: EvaderVectorEnv):
    """An SB3 ``VecEnv`` over a Gymnasium vector environment in same-step autoreset mode."""
    from gymnasium.vector import AutoresetMode
    from stable_baselines3.common.vec_env import VecEnv

    if env.metadata["autoreset_mode"] != AutoresetMode.SAME_STEP:
        raise ValueError("the SB3 adapter needs autoreset_mode='SameStep'")

    class GymnasiumVecEnv(VecEnv):
        def __init__(self):
            self.env = env  # before the base class asks it for render_mode
            super().__init__(env.num_envs, env.single_observation_space, env.single_action_space)
            self.outcomes: list[str] = []  # every finished episode's outcome, in order
            self._actions = None

        def reset(self):
            seeds = None if all(s is None for s in self._seeds) else list(self._seeds)
            obs, _ = self.env.reset(seed=seeds)
            self._reset_seeds()
            return obs

        def step_async(self, actions):
            self._actions = actions

        def step_wait(self):
            obs, rewards, terminated, truncated, info = self.env.step(self._actions)
            dones = terminated | truncated
            infos: list[dict] = [{} for _ in range(self.num_envs)]
            for i in np.flatnonzero(dones):
                outcome = info["final_info"]["outcome"][i]
                infos[i] = {
                    "terminal_observation": info["final_obs"][i],
                    "TimeLimit.truncated": bool(truncated[i] and not terminated[i]),
                    "outcome": outcome,
                }
                self.outcomes.append(outcome)
            return obs, rewards.astype(np.float32), dones, infos

        def close(self):
            self.env.close()

        def get_attr(self, attr_name, indices=None):
            return [getattr(self.env, attr_name) for _ in self._get_indices(indices)]

        def set_attr(self, attr_name, value, indices=None):
            raise AttributeError(f"cannot set {attr_name!r} on the vector environment")

        def env_method(self, method_name, *method_args, indices=None, **method_kwargs):
            raise AttributeError(f"the vector environment has no per-environment method {method_name!r}")

        def env_is_wrapped(self, wrapper_class, indices=None):
            return [False for _ in self._get_indices(indices)]

    return GymnasiumVecEnv()


def config_for(args, pursuers: str = "oa-ecbvc") -> EnvConfig:
    params = {"obstacles": args.obstacles} if args.scenario in ("fig5", "large-world", "forest-random") else {}
    return EnvConfig(
        pursuers=pursuers,
        max_time=args.max_time,
        normalize=True,
        safe_actions=args.safe_actions,
        scenario_params=params,
        rewards=Rewards(capture_progress=args.capture_progress),
    )


def escape_curve(outcomes_per_rollout: list[list[str]], steps_per_rollout: int):
    """(env-steps at each rollout's end, escape rate, capture rate, episodes) per rollout."""
    rows = []
    for r, outcomes in enumerate(outcomes_per_rollout):
        c = Counter(outcomes)
        n = len(outcomes)
        rows.append(
            {
                "env_steps": (r + 1) * steps_per_rollout,
                "episodes": n,
                "escape_rate": c["escaped"] / n if n else float("nan"),
                "capture_rate": c["captured"] / n if n else float("nan"),
            }
        )
    return rows


def evaluate_policy(model, vecnorm, args, strategy: str, seeds) -> dict:
    """The trained evader (deterministic) against ``strategy`` on ``seeds``."""
    env = EvaderEnv(args.scenario, config_for(args, strategy))
    outcomes, times = Counter(), []
    for seed in seeds:
        obs, _ = env.reset(seed=int(seed))
        while True:
            action, _ = model.predict(vecnorm.normalize_obs(obs[None, :]), deterministic=True)
            obs, _, terminated, truncated, info = env.step(action[0])
            if terminated or truncated:
                outcomes[info["outcome"]] += 1
                times.append(env.game.k * env.game.scenario.dt)
                break
    return _summary(outcomes, times, len(seeds))


def evaluate_strategy_evader(args, strategy: str, evader: str, seeds) -> dict:
    """A strategy evader against ``strategy`` on the same seeds (``simulate``)."""
    cfg = config_for(args, strategy)
    outcomes, times = Counter(), []
    for seed in seeds:
        r = encircle.simulate(
            encircle.load_scenario(args.scenario, seed=int(seed), **cfg.scenario_params),
            strategy,
            evader,
            seed=int(seed),
            max_time=args.max_time,
        )
        outcomes[r.metrics.outcome] += 1
        times.append(r.metrics.steps * r.trajectory.scenario.dt)
    return _summary(outcomes, times, len(seeds))


def _summary(outcomes: Counter, times: list[float], n: int) -> dict:
    return {
        "episodes": n,
        "escaped": outcomes["escaped"] / n,
        "captured": outcomes["captured"] / n,
        "timeout": outcomes["timeout"] / n,
        "mean_time_s": float(np.mean(times)),
    }


def save_model(model, vecnorm, vector: EvaderVectorEnv, args, command: str, train_s: float) -> None:
    """The model (.zip) and, beside it, the metadata the ``policy`` evader loads it with
    (:func:`encircle.learned.write_metadata`): the environment's settings and the
    ``VecNormalize`` statistics."""
    from encircle.learned import write_metadata

    args.model.parent.mkdir(parents=True, exist_ok=True)
    model.save(args.model)
    stats = {
        "mean": vecnorm.obs_rms.mean,
        "var": vecnorm.obs_rms.var,
        "epsilon": vecnorm.epsilon,
        "clip": vecnorm.clip_obs,
    }
    training = {
        "command": command,
        "timesteps": int(model.num_timesteps),
        "seed": args.seed,
        "pursuers": "oa-ecbvc",
        "train_seconds": round(train_s, 1),
    }
    size = vector.single_observation_space.shape[0]
    meta = write_metadata(args.model, args.scenario, config_for(args), size, "PPO", stats, training)
    print(f"wrote {args.model} and {meta}")


def plot_curve(rows, path: Path, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    steps = np.array([r["env_steps"] for r in rows]) / 1000.0
    esc = np.array([r["escape_rate"] for r in rows])
    cap = np.array([r["capture_rate"] for r in rows])
    fig, ax = plt.subplots(figsize=(6.0, 3.4), dpi=100)
    ax.plot(steps, esc, color="tab:red", lw=1.0, alpha=0.35)
    ax.plot(steps, cap, color="tab:blue", lw=1.0, alpha=0.35)
    k = max(1, len(rows) // 15)
    if len(rows) >= k:
        kernel = np.ones(k) / k
        ax.plot(steps[k - 1 :], np.convolve(esc, kernel, mode="valid"), color="tab:red", lw=2.0, label="escaped")
        ax.plot(steps[k - 1 :], np.convolve(cap, kernel, mode="valid"), color="tab:blue", lw=2.0, label="captured")
    ax.set_xlabel("training env-steps [thousands]")
    ax.set_ylabel("fraction of episodes")
    ax.set_ylim(-0.02, 1.02)
    ax.grid(alpha=0.3)
    ax.legend(loc="center right")
    ax.set_title(title, fontsize=10)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="open")
    ap.add_argument("--obstacles", type=int, default=4, help="obstacles of fig5-like scenarios")
    ap.add_argument("--num-envs", type=int, default=16)
    ap.add_argument("--timesteps", type=int, default=300_000)
    ap.add_argument("--n-steps", type=int, default=128, help="PPO rollout length per sub-environment")
    ap.add_argument("--max-time", type=float, default=30.0, help="episode length [s]")
    ap.add_argument("--capture-progress", type=float, default=1.0, help="shaping weight on d_c [1/m]")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--threads", type=int, default=1, help="torch threads")
    ap.add_argument("--safe-actions", action="store_true", help="project moves into the evader's cell")
    ap.add_argument("--backend", choices=["auto", "batch", "games"], default="auto", help="vector env backend")
    ap.add_argument("--eval-start", type=int, default=100_000, help="first held-out seed")
    ap.add_argument("--eval-seeds", type=int, default=50)
    ap.add_argument("--strategies", nargs="+", default=STRATEGIES)
    ap.add_argument("--plot", type=Path, default=Path("train_evader.png"))
    ap.add_argument("--json", type=Path, default=None)
    ap.add_argument(
        "--model", type=Path, default=None, help="save the trained policy here (.zip) with its metadata (.json)"
    )
    args = ap.parse_args(argv)

    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.vec_env import VecNormalize

    torch.set_num_threads(args.threads)
    vector = EvaderVectorEnv(
        args.num_envs, args.scenario, config_for(args), autoreset_mode="SameStep", backend=args.backend
    )
    backend = type(vector.vector.backend).__name__
    sb3_env = make_sb3_vec_env(vector)
    sb3_env.seed(args.seed)
    vecnorm = VecNormalize(sb3_env, norm_obs=True, norm_reward=True, gamma=0.99)
    per_rollout: list[list[str]] = []

    class Outcomes(BaseCallback):
        def _on_rollout_start(self) -> None:
            self._first = len(sb3_env.outcomes)

        def _on_rollout_end(self) -> None:
            per_rollout.append(sb3_env.outcomes[self._first :])
            c = Counter(per_rollout[-1])
            n = max(1, len(per_rollout[-1]))
            print(
                f"  {self.num_timesteps:8d} env-steps: {len(per_rollout[-1]):4d} episodes, "
                f"escaped {c['escaped'] / n:5.1%}, captured {c['captured'] / n:5.1%}",
                flush=True,
            )

        def _on_step(self) -> bool:
            return True

    n_steps = args.n_steps
    batch = min(256, n_steps * args.num_envs)
    model = PPO(
        "MlpPolicy",
        vecnorm,
        n_steps=n_steps,
        batch_size=batch,
        n_epochs=5,
        learning_rate=3e-4,
        gamma=0.99,
        gae_lambda=0.95,
        ent_coef=0.0,
        seed=args.seed,
        device="cpu",
        verbose=0,
    )
    print(
        f"training: PPO, {args.scenario}, evader vs oa-ecbvc, {args.num_envs} envs ({backend}), "
        f"{args.timesteps} env-steps"
    )
    t0 = time.perf_counter()
    model.learn(total_timesteps=args.timesteps, callback=Outcomes())
    train_s = time.perf_counter() - t0
    rows = escape_curve(per_rollout, n_steps * args.num_envs)
    print(f"trained in {train_s:.0f} s ({model.num_timesteps / train_s:.0f} env-steps/s with learning)")
    command = "python examples/train_evader.py " + " ".join(sys.argv[1:] if argv is None else argv)
    if args.model is not None:
        save_model(model, vecnorm, vector, args, command, train_s)

    vecnorm.training = False
    seeds = range(args.eval_start, args.eval_start + args.eval_seeds)
    evaluation: dict[str, dict] = {}
    print(f"evaluation on seeds {seeds.start}..{seeds.stop - 1} ({len(seeds)} episodes each, {args.max_time:g} s)")
    print(f"  {'pursuers':10s} {'evader':17s} {'escaped':>8s} {'captured':>9s} {'timeout':>8s} {'mean t [s]':>11s}")
    for strategy in args.strategies:
        evaluation[strategy] = {"trained": evaluate_policy(model, vecnorm, args, strategy, seeds)}
        for evader in REFERENCE_EVADERS:
            evaluation[strategy][evader] = evaluate_strategy_evader(args, strategy, evader, seeds)
        for evader, s in evaluation[strategy].items():
            print(
                f"  {strategy:10s} {evader:17s} {s['escaped']:8.0%} {s['captured']:9.0%} {s['timeout']:8.0%} "
                f"{s['mean_time_s']:11.1f}"
            )
    title = f"PPO evader vs oa-ecbvc, {args.scenario}, {args.num_envs} envs"
    plot_curve(rows, args.plot, title)
    print(f"wrote {args.plot}")
    result = {
        "command": command,
        "scenario": args.scenario,
        "backend": backend,
        "timesteps": int(model.num_timesteps),
        "train_seconds": round(train_s, 1),
        "curve": rows,
        "evaluation": evaluation,
    }
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(result, indent=1) + "\n", encoding="utf-8")
        print(f"wrote {args.json}")
    return result


if __name__ == "__main__":
    main()
