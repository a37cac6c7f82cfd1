"""A trained policy as an evader strategy: ``policy`` (optional extra ``encircle[train]``).

``evader: {strategy: policy, params: {path: MODEL}}`` in a scenario file, or
``encircle run open --evader policy --param path=MODEL``: the evader is a policy trained
on ``encircle/Evader-v0`` (:mod:`encircle.envs`) — a Stable-Baselines3 model (``.zip``;
PPO, SAC, TD3, A2C, DDPG) or a TorchScript module (``.pt``, ``.pth`` or ``.ts``; a
module mapping a (1, size) float32 batch of observations to (1, 2) actions) — with its
metadata beside it, ``MODEL`` with the suffix ``.json`` (:func:`write_metadata` writes
it; ``examples/train_evader.py --model`` calls it).

Nothing from the file runs: an SB3 zip is rebuilt from its plain JSON and its
weights-only ``policy.pth`` (:mod:`encircle.policy_files`). A file that cannot be read
so (pickled objects it needs) and any TorchScript module (a program) are refused by name
unless the ``trust`` parameter is true (``--trust-model``): then SB3's ``load`` or
``torch.jit.load`` reads it, running whatever code it holds (docs/rl.md).

Each step the strategy shows the policy exactly what the environment showed the
learner, and moves the evader as the environment moved it:

==========================  ==============================================================
observation                 :func:`encircle.envs.game.observations`, the environment's own
                            assembly, on the planners' positions; velocities from the last
                            two samples; the time left counts down the training
                            ``max_time``; then :class:`encircle.envs.spaces.Scaling`
                            (``normalize``) and the recorded running mean and variance
                            (SB3's ``VecNormalize``: (x − μ)/√(σ² + ε), clipped to ±clip)
action                      deterministic (``predict(deterministic=True)``; a TorchScript
                            module's output); the velocity by ``Scaling.velocity``
                            (a·v_max when ``normalize``), saturated to v_max, the target
                            p + v·Δt (``encircle.dynamics.single``)
safety                      the target projected into the evader's own cell — the
                            projection of ``EnvConfig(safe_actions=True)`` and of every
                            evader strategy (:class:`~encircle.strategies.evaders.EvaderStrategy`)
==========================  ==============================================================

So a policy trained with ``safe_actions=True`` replays its environment episode exactly
through :func:`encircle.simulate` (same seed, same trajectory: ``tests/test_learned.py``).
One trained with ``safe_actions=False`` (the environment rejects a colliding move and
the robot stays put) is projected instead, since a strategy cannot know this step's
pursuer moves: the evader stays collision-free either way.

Metadata (JSON; :func:`read_metadata` checks it):

=========================  ===================================================================
``encircle_policy``        1 (the format's version)
``algorithm``              the SB3 class (``PPO``, ``SAC``, ...) or ``torchscript``; the
                           ``algorithm`` parameter overrides it, and without either an SB3
                           zip's class is read from its saved data
``scenario``               what it was trained on (text, for people)
``observation_size``       the length of an observation, 4 + 2n + 3s + 6
``env``                    ``normalize`` (bool), ``obstacle_slots`` s, ``safe_actions``
                           (bool), ``max_time`` [s] of the training episodes
``observation_normalization``  null, or ``mean``, ``var`` (lists of the size), ``epsilon``,
                           ``clip``
``training``               free-form (command, steps, seed)
=========================  ===================================================================

Loaded models are cached per process by path and modification time (a ``sweep`` or
``compare`` worker loads each file once). In a game of several evaders each evader's mind
gives the network its own observation (every pursuer and itself); under a sensing key
the policy is refused by name.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from .dynamics import single
from .errors import InputError
from .names import TORCHSCRIPT
from .policy_files import MAX_MODEL_BYTES, SB3_ALGORITHMS, NeedsTrust, load_sb3, read_members, sb3_algorithm
from .reading import check_regular, read_text
from .settings import check_keys, choice, number
from .strategies.base import builtin
from .strategies.evaders import EvaderStrategy
from .world.loader import MAX_FILE_BYTES, parse_mapping
from .world.scene import Scene

__all__ = ["FORMAT", "LoadedPolicy", "PolicyEvader", "load_policy", "read_metadata", "write_metadata"]

#: The metadata format's version (``encircle_policy``).
FORMAT = 1
SB3_SUFFIXES = (".zip",)
TORCHSCRIPT_SUFFIXES = (".pt", ".pth", ".ts")
INSTALL = "the train extra: pip install torch==2.13.0 stable-baselines3 (a CPU build of torch)"

_METADATA_KEYS = (
    "encircle_policy",
    "algorithm",
    "scenario",
    "observation_size",
    "env",
    "observation_normalization",
    "training",
)
_ENV_KEYS = ("normalize", "obstacle_slots", "safe_actions", "max_time")
_NORM_KEYS = ("mean", "var", "epsilon", "clip")


def metadata_path(model: str | Path) -> Path:
    """The metadata file of ``model``: the same name with the suffix ``.json``."""
    return Path(model).with_suffix(".json")


def write_metadata(
    model: str | Path,
    scenario: str,
    env,
    observation_size: int,
    algorithm: str,
    normalization: dict[str, Any] | None = None,
    training: dict[str, Any] | None = None,
) -> Path:
    """Write the metadata of ``model`` beside it (:func:`metadata_path`); returns its path.

    env : the :class:`encircle.envs.EnvConfig` the policy was trained with (its
    ``max_time`` resolved: the episodes' length [s]); normalization : SB3
    ``VecNormalize`` statistics as ``{mean, var, epsilon, clip}`` (None: none).
    """
    if env.max_time is None:
        raise ValueError("write_metadata: give the EnvConfig's max_time (the training episodes' length)")
    meta = {
        "encircle_policy": FORMAT,
        "algorithm": algorithm,
        "scenario": scenario,
        "observation_size": int(observation_size),
        "env": {
            "normalize": bool(env.normalize),
            "obstacle_slots": int(env.obstacle_slots),
            "safe_actions": bool(env.safe_actions),
            "max_time": float(env.max_time),
        },
        "observation_normalization": None
        if normalization is None
        else {
            "mean": [float(x) for x in np.asarray(normalization["mean"]).reshape(-1)],
            "var": [float(x) for x in np.asarray(normalization["var"]).reshape(-1)],
            "epsilon": float(normalization["epsilon"]),
            "clip": float(normalization["clip"]),
        },
        "training": dict(training or {}),
    }
    path = metadata_path(model)
    path.write_text(json.dumps(meta, indent=1) + "\n", encoding="utf-8")
    return path


def read_metadata(model: str | Path) -> dict[str, Any]:
    """The checked metadata of ``model``; InputError naming the file and the key."""
    path = metadata_path(model)
    if not path.is_file():
        raise InputError(f"{model}: no metadata {path.name} beside it (examples/train_evader.py --model writes it)")
    meta = parse_mapping(read_text(path, what="policy metadata", max_bytes=MAX_FILE_BYTES), ".json", path)
    where = str(path)
    try:
        check_keys(meta, "", _METADATA_KEYS, required=("encircle_policy", "observation_size", "env"))
        if meta["encircle_policy"] != FORMAT:
            raise InputError(f"encircle_policy: expected {FORMAT}, got {meta['encircle_policy']!r}")
        number(meta["observation_size"], "observation_size", integer=True, positive=True)
        env = check_keys(meta["env"], "env", _ENV_KEYS, required=_ENV_KEYS)
        for key in ("normalize", "safe_actions"):
            if not isinstance(env[key], bool):
                raise InputError(f"env.{key}: expected true or false, got {env[key]!r}")
        number(env["obstacle_slots"], "env.obstacle_slots", integer=True, non_negative=True)
        number(env["max_time"], "env.max_time", positive=True)
        norm = meta.get("observation_normalization")
        if norm is not None:
            check_keys(norm, "observation_normalization", _NORM_KEYS, required=_NORM_KEYS)
            for key in ("mean", "var"):
                values = norm[key]
                if not isinstance(values, list) or len(values) != meta["observation_size"]:
                    raise InputError(
                        f"observation_normalization.{key}: expected a list of observation_size "
                        f"({meta['observation_size']}) numbers"
                    )
                for i, x in enumerate(values):
                    number(x, f"observation_normalization.{key}[{i}]", non_negative=key == "var")
            number(norm["epsilon"], "observation_normalization.epsilon", non_negative=True)
            number(norm["clip"], "observation_normalization.clip", positive=True)
        if "algorithm" in meta:
            choice(meta["algorithm"], "algorithm", (*SB3_ALGORITHMS, TORCHSCRIPT))
    except InputError as e:
        raise InputError(f"{where}: {e}") from None
    return meta


class LoadedPolicy:
    """A policy file with its metadata: ``act(observation)`` → action (deterministic).

    Built by :func:`load_policy` (cached); ``observation_size`` from the model (SB3) or
    the metadata (TorchScript, checked against the module by one call).
    """

    def __init__(self, path: Path, algorithm: str, model: Any, meta: dict[str, Any]):
        self.path = path
        self.algorithm = algorithm
        self.model = model
        self.meta = meta
        self.env: dict[str, Any] = meta["env"]
        self.observation_size = int(meta["observation_size"])
        norm = meta.get("observation_normalization")
        self._mean = self._scale = None
        self._clip = math.inf
        if norm is not None:
            self._mean = np.asarray(norm["mean"], dtype=np.float64)
            self._var = np.asarray(norm["var"], dtype=np.float64)
            self._epsilon = float(norm["epsilon"])
            self._clip = float(norm["clip"])
        if algorithm == TORCHSCRIPT:
            self._check_torchscript()

    def normalize(self, observation: np.ndarray) -> np.ndarray:
        """The observation as the policy was trained on it: (x − μ)/√(σ² + ε), clipped
        (SB3's ``VecNormalize.normalize_obs``), float32; unchanged without statistics."""
        if self._mean is None:
            return observation
        z = np.clip((observation - self._mean) / np.sqrt(self._var + self._epsilon), -self._clip, self._clip)
        return z.astype(np.float32)

    def act(self, observation: np.ndarray) -> np.ndarray:
        """(2,) float64 action for one (size,) float32 observation (before :meth:`normalize`)."""
        batch = self.normalize(observation)[None, :]
        if self.algorithm == TORCHSCRIPT:
            out = self._torch_call(batch)
        else:
            out, _ = self.model.predict(batch, deterministic=True)
        return np.asarray(out, dtype=np.float64).reshape(2)

    def _torch_call(self, batch: np.ndarray) -> np.ndarray:
        import torch

        with torch.no_grad():
            out = self.model(torch.as_tensor(batch, dtype=torch.float32))
        if not isinstance(out, torch.Tensor):
            raise InputError(f"{self.path}: the TorchScript module returned {type(out).__name__}, not a tensor")
        return out.detach().cpu().numpy()

    def _check_torchscript(self) -> None:
        size = self.observation_size
        try:
            out = self._torch_call(np.zeros((1, size), dtype=np.float32))
        except InputError:
            raise
        except Exception as e:  # a TorchScript module raises its own errors on a bad input
            first = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
            raise InputError(
                f"{self.path}: the TorchScript module does not take a (1, {size}) observation "
                f"(observation_size of {metadata_path(self.path).name}): {first}"
            ) from None
        if out.size != 2:
            raise InputError(f"{self.path}: the TorchScript module returns {out.size} numbers, not a (1, 2) action")

    def check_scene(self, scene: Scene) -> None:
        """InputError unless the policy observes what this scenario gives (its size)."""
        sc = scene.scenario
        n, s = sc.pursuers.size, int(self.env["obstacle_slots"])
        size = 4 + 2 * n + 3 * s + 6
        if size != self.observation_size:
            raise InputError(
                f"{self.path}: the policy observes {self.observation_size} numbers, but scenario {sc.name!r} "
                f"gives {size} ({n} pursuers, {s} obstacle slots): it was trained for another team size"
            )


_CACHE: dict[tuple, LoadedPolicy] = {}


TRUST_HINT = "pass --trust-model (params.trust: true) only for a file from someone you trust"


def load_policy(path: str | Path, algorithm: str = "", trust: bool = False) -> LoadedPolicy:
    """The policy at ``path`` with its metadata, loaded once per process for each
    (path, modification times, algorithm, trust); InputError naming the file on any problem.
    A ``path`` where no file is, that names a model the package ships
    (``models/evader-open``, see :mod:`encircle.recipes`), is that model.

    An SB3 zip is rebuilt from its plain data and weights, unpickling nothing
    (:mod:`encircle.policy_files`); a file that cannot be read so, and any TorchScript
    module, is refused by name unless ``trust``: then SB3's ``load`` (which unpickles the
    zip's objects) or ``torch.jit.load`` (which runs the module's code) reads it.
    """
    from .recipes import find_recipe, near_recipes

    p = Path(path)
    if not p.is_file():
        shipped = None if p.exists() else find_recipe(path, "model")
        if shipped is None:
            missing = f"no such file{near_recipes(path, 'model')}" if not p.exists() else "not a file"
            raise InputError(f"policy.path: {path}: {missing}")
        p = shipped.path
    meta_file = metadata_path(p)
    try:
        key = (str(p.resolve()), os.stat(p).st_mtime_ns, os.stat(meta_file).st_mtime_ns, algorithm, trust)
    except OSError:
        key = None
    if key is not None and key in _CACHE:
        return _CACHE[key]
    suffix = p.suffix.lower()
    if suffix not in SB3_SUFFIXES + TORCHSCRIPT_SUFFIXES:
        raise InputError(
            f"{path}: expected a Stable-Baselines3 model (.zip) or a TorchScript module "
            f"({', '.join(TORCHSCRIPT_SUFFIXES)}), got a {suffix or 'suffix-less'} file"
        )
    meta = read_metadata(p)
    if suffix in TORCHSCRIPT_SUFFIXES:
        if algorithm not in ("", TORCHSCRIPT):
            raise InputError(f"policy.algorithm: {algorithm!r} for the TorchScript module {path}")
        if not trust:
            raise InputError(f"{path}: a TorchScript module is a program that runs when loaded and called; "
                             f"{TRUST_HINT}")
        loaded = LoadedPolicy(p, TORCHSCRIPT, _load_torchscript(p), meta)
    else:
        _require("torch")
        _require("stable_baselines3")
        members = read_members(p, ("data", "policy.pth"))
        name = algorithm or meta.get("algorithm") or sb3_algorithm(p, members)
        if name not in SB3_ALGORITHMS:
            raise InputError(f"{path}: algorithm {name!r} is not one of {', '.join(SB3_ALGORITHMS)}")
        try:
            model = load_sb3(p, name, members)
        except NeedsTrust as e:
            if not trust:
                raise InputError(f"{path}: loading it would unpickle code from the file ({e}); {TRUST_HINT}") from None
            model = _load_sb3(p, name).policy
        loaded = LoadedPolicy(p, name, model, meta)
        _check_sb3_spaces(loaded)
    if key is not None:
        _CACHE[key] = loaded
    return loaded


def _require(module: str):
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError:
        raise InputError(f"the policy evader needs {module}: {INSTALL}") from None


def _load_torchscript(path: Path):
    """``torch.jit.load``, which runs the module's code: only for a trusted file."""
    torch = _require("torch")
    check_regular(path, what="policy model", max_bytes=MAX_MODEL_BYTES)
    try:
        module = torch.jit.load(str(path), map_location="cpu")
    except Exception as e:  # torch raises RuntimeError / ValueError on a non-TorchScript file
        first = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
        raise InputError(f"{path}: not a TorchScript module ({first})") from None
    module.eval()
    return module


def _load_sb3(path: Path, algorithm: str):
    """SB3's own ``load``, which unpickles the zip's objects: only for a trusted file."""
    _require("torch")
    sb3 = _require("stable_baselines3")
    cls = getattr(sb3, algorithm)
    # Schedules are pickled functions: they are not needed to act, and may not unpickle.
    custom = {"learning_rate": 0.0, "lr_schedule": lambda _: 0.0, "clip_range": lambda _: 0.0}
    try:
        return cls.load(str(path), device="cpu", custom_objects=custom)
    except Exception as e:  # SB3 raises zipfile, pickle, key and value errors on a bad file
        first = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
        raise InputError(f"{path}: not a Stable-Baselines3 {algorithm} model ({first})") from None


def _check_sb3_spaces(policy: LoadedPolicy) -> None:
    obs_shape = tuple(policy.model.observation_space.shape or ())
    act_shape = tuple(policy.model.action_space.shape or ())
    if obs_shape != (policy.observation_size,):
        raise InputError(
            f"{policy.path}: the model observes {obs_shape}, its metadata says observation_size "
            f"{policy.observation_size}"
        )
    if act_shape != (2,):
        raise InputError(f"{policy.path}: the model's actions have shape {act_shape}, not (2,) (a velocity)")


@builtin("policy")
class PolicyEvader(EvaderStrategy):
    """A trained policy (module docstring): deterministic, projected into its own cell."""

    # The network was trained on the environment's observation: every pursuer's position
    # and its own. With several evaders each evader's mind gets exactly that (the other
    # evaders cut its cell, not its input); it has no input for a robot it cannot see.
    limited_sensing = False

    def __init__(self, params: Any = None):
        super().__init__(params)
        self.policy = load_policy(self.params.path, self.params.algorithm, self.params.trust)

    def reset(self, scene: Scene, rng: np.random.Generator) -> None:
        from .envs.game import EVADER, EnvConfig, PursuitGame
        from .envs.spaces import Scaling
        from .world.scenario import steps_for

        super().reset(scene, rng)
        self.policy.check_scene(scene)
        sc = scene.scenario
        env = self.policy.env
        max_time = float(env["max_time"])
        config = EnvConfig(
            normalize=env["normalize"],
            obstacle_slots=int(env["obstacle_slots"]),
            safe_actions=env["safe_actions"],
            max_time=max_time,
        )
        # The environment's view of this scenario as the network was trained on it, one
        # evader (every pursuer and itself): its observation bounds and scaling.
        if sc.evader.size > 1:
            first = dataclasses.replace(sc.evader, positions=sc.evader.positions[:1], radii=sc.evader.radii[:1])
            sc = dataclasses.replace(sc, evader=first)
        game = PursuitGame(sc, (EVADER,), config)
        self._evader_name = EVADER
        self._bounds = game.observation_bounds()
        self._scaling = Scaling(game)
        self._slots = config.obstacle_slots
        self._max_steps = steps_for(max_time, sc.dt)
        self._dt = sc.dt
        self._speed = sc.evader.max_speed
        self._last: np.ndarray | None = None

    def observation(self, obs) -> np.ndarray:
        """The learner's raw observation (before scaling) of the planners' positions."""
        from .envs.game import observations, time_left

        positions = np.vstack([obs.pursuers, obs.evader[None, :]])
        velocities = np.zeros_like(positions) if self._last is None else (positions - self._last) / self._dt
        self._last = positions
        # Past the training max_time the time left clips to 0, as the observation space does.
        left = time_left(obs.step, self._max_steps)
        table = observations(
            self.scene, self._slots, self._bounds, positions, velocities, obs.encirclement_distance, left
        )
        return table[-1]

    def wish(self, obs, centroid):
        action = self.policy.act(self._scaling.observation(self.observation(obs)))
        v = self._scaling.velocity(self._evader_name, action)
        return single.step(obs.evader, single.saturate(v, self._speed), self._dt)
