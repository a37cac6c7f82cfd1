"""Reading a trained policy's file without running code from it.

A Stable-Baselines3 ``.zip`` holds a JSON member ``data`` (hyperparameters, and objects
such as the spaces, the policy class and schedules as base64 pickles under
``:serialized:``) and the network weights as ``state_dict`` files (``policy.pth``).
SB3's own ``load`` unpickles every ``:serialized:`` field, so opening a file runs
whatever code its author put there. :func:`load_sb3` instead rebuilds the network
from what is plain JSON and reads the weights with ``torch.load(weights_only=True)``
(tensors, numbers, strings and containers; no class is imported):

==========================  ==============================================================
the algorithm               the metadata's ``algorithm``, else told apart by the plain
                            hyperparameters of ``data`` (:func:`sb3_algorithm`)
the policy class            the algorithm's ``MlpPolicy``; ``data.policy_class`` must name
                            it (its ``__module__`` and ``__init__`` texts, never unpickled)
``policy_kwargs``           plain JSON (``net_arch``, ``log_std_init``, ...) or refused:
                            an ``activation_fn`` or any other object is pickled
the spaces                  Box spaces rebuilt from the texts SB3 writes beside the pickle:
                            ``dtype``, ``_shape``, ``low`` and ``high`` (numbers only)
the weights                 ``policy.pth`` read from memory with ``weights_only=True``,
                            loaded strictly (every tensor, the right shapes)
==========================  ==============================================================

What cannot be rebuilt this way (another policy class, pickled ``policy_kwargs``, a
space that is not a Box) raises :class:`NeedsTrust`, as does a TorchScript module: a
TorchScript archive is a program (its code runs in TorchScript's interpreter when it
is called and its constants are read by torch's unpickler); PyTorch's security policy
says to run one only from a provider you trust, and there is no weights-only way to
load it. A trusted file (``trust``) is loaded by SB3's ``load`` or ``torch.jit.load``.

Every member is read from the zip through the bounded reader, with size caps checked
against the declared sizes before anything inflates, and again while it is read
(:func:`read_members`).
"""

from __future__ import annotations

import io
import json
import re
from pathlib import Path
from typing import Any

import numpy as np

from .errors import InputError
from .names import SB3_ALGORITHMS  # Stable-Baselines3's algorithms, by class name

__all__ = [
    "MAX_MEMBER_BYTES",
    "MAX_MODEL_BYTES",
    "SB3_ALGORITHMS",
    "NeedsTrust",
    "load_sb3",
    "read_members",
    "sb3_algorithm",
]

#: The largest policy file read [bytes] (the shipped model is 0.2 MB).
MAX_MODEL_BYTES = 256 * 2**20
#: The largest member of a policy zip, inflated [bytes]; the members of one inflate to
#: at most :data:`MAX_MODEL_BYTES` in all.
MAX_MEMBER_BYTES = 64 * 2**20
#: The most members a policy zip may have (SB3 writes six).
MAX_MEMBERS = 64
#: SB3 algorithms whose policy takes ``use_sde`` from the algorithm (on-policy ones).
_ON_POLICY = ("A2C", "PPO")
_BOX = "<class 'gymnasium.spaces.box.Box'>"
_NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*(?:[eE][-+]?\d+)?|\.\d+(?:[eE][-+]?\d+)?|inf)")


class NeedsTrust(Exception):
    """Loading the file needs unpickling (or running) something from it: ``reason`` says what."""


def read_members(path: Path, names: tuple[str, ...]) -> dict[str, bytes]:
    """The members ``names`` of the zip archive ``path`` (those it has), read through the
    bounded reader (:mod:`encircle.reading`): the file at most :data:`MAX_MODEL_BYTES`,
    the members' declared sizes checked before any inflates, each read at most
    :data:`MAX_MEMBER_BYTES`; InputError naming the file otherwise."""
    from .reading import open_zip, read_member

    with open_zip(
        path, what="policy model", max_bytes=MAX_MODEL_BYTES, max_members=MAX_MEMBERS, max_inflated=MAX_MODEL_BYTES
    ) as archive:
        present = set(archive.namelist())
        return {name: read_member(archive, name, where=path, max_bytes=MAX_MEMBER_BYTES) for name in names
                if name in present}


def _data(path: Path, members: dict[str, bytes]) -> dict[str, Any]:
    try:
        data = json.loads(members["data"].decode())
    except (KeyError, UnicodeDecodeError, json.JSONDecodeError, RecursionError):
        raise InputError(f"{path}: not a Stable-Baselines3 model (no readable 'data' in a zip archive)") from None
    if not isinstance(data, dict):
        raise InputError(f"{path}: not a Stable-Baselines3 model ('data' is not a JSON object)")
    return data


def sb3_algorithm(path: Path, members: dict[str, bytes]) -> str:
    """The SB3 class that saved ``path``, told from the plain JSON of its ``data``
    member (the hyperparameters tell the algorithms apart); InputError when it cannot tell."""
    data = _data(path, members)
    keys = set(data)
    policy = data.get("policy_class")
    module = str(policy.get("__module__", "")) if isinstance(policy, dict) else ""
    if "target_entropy" in keys or ".sac." in module:
        return "SAC"
    if "policy_delay" in keys or ".td3." in module:
        return "TD3"  # DDPG is TD3 with one update per step: the same actor
    if "clip_range" in keys or "n_epochs" in keys:
        return "PPO"
    if "vf_coef" in keys:
        return "A2C"  # on-policy, without PPO's clipping and epochs
    names = ", ".join(SB3_ALGORITHMS)
    raise InputError(f"{path}: cannot tell which algorithm saved it: give params.algorithm ({names})")


def _plain(value: Any) -> bool:
    """Whether ``value`` is JSON with nothing pickled inside."""
    if isinstance(value, dict):
        return ":serialized:" not in value and all(_plain(v) for v in value.values())
    if isinstance(value, list):
        return all(_plain(v) for v in value)
    return True


#: Activation functions a policy's ``activation_fn`` may name (``torch.nn`` classes).
ACTIVATIONS = ("ELU", "GELU", "LeakyReLU", "Mish", "ReLU", "SELU", "SiLU", "Sigmoid", "Softplus", "Tanh")
#: Keys of pickled ``policy_kwargs`` that only training reads (the optimiser), or that
#: hold SB3's default (the flattening features extractor): left out.
_TRAINING_ONLY = {
    "optimizer_class": None,
    "optimizer_kwargs": None,
    "features_extractor_class": "<class 'stable_baselines3.common.torch_layers.FlattenExtractor'>",
}


def _policy_kwargs(saved: Any) -> dict[str, Any]:
    """The policy's keyword arguments from ``data.policy_kwargs``: plain JSON as it is;
    a pickled dict (SB3 pickles it when it holds a class: A2C's optimiser, an
    ``activation_fn``) from the texts SB3 writes beside the pickle, where each key must
    be plain JSON, a ``torch.nn`` activation of :data:`ACTIVATIONS`, or a training-only
    setting; NeedsTrust otherwise."""
    if not isinstance(saved, dict):
        raise NeedsTrust("its policy_kwargs are not a mapping")
    pickled = ":serialized:" in saved
    if pickled and saved.get(":type:") != "<class 'dict'>":
        raise NeedsTrust("its policy_kwargs are a pickled object")
    out: dict[str, Any] = {}
    for key, value in saved.items():
        if key in (":type:", ":serialized:", "device"):
            continue
        if pickled and key in _TRAINING_ONLY:
            if _TRAINING_ONLY[key] not in (None, value):
                raise NeedsTrust(f"its policy_kwargs.{key} is {str(value)[:80]}")
            continue
        if pickled and key == "activation_fn":
            m = re.fullmatch(r"<class 'torch\.nn\.modules\.activation\.(\w+)'>", str(value))
            if m is None or m.group(1) not in ACTIVATIONS:
                raise NeedsTrust(f"its policy_kwargs.activation_fn is {str(value)[:80]}")
            import torch

            out[key] = getattr(torch.nn, m.group(1))
            continue
        if (pickled and isinstance(value, str)) or not _plain(value):
            raise NeedsTrust(f"its policy_kwargs.{key} is a pickled object")
        out[key] = value
    return out


def _numbers(text: Any, count: int, what: str) -> np.ndarray:
    """The ``count`` numbers of numpy's printed array ``text`` (``[-1. -1.]``)."""
    if not isinstance(text, str) or "..." in text:
        raise NeedsTrust(f"{what} is not written out as numbers")
    body = text.strip().removeprefix("[").removesuffix("]").replace("\n", " ")
    items = body.split()
    if len(items) != count or not all(_NUMBER.fullmatch(x) for x in items):
        raise NeedsTrust(f"{what} is not {count} numbers")
    return np.asarray([float(x) for x in items], dtype=np.float32)


def _box(data: dict[str, Any], key: str):
    from gymnasium import spaces

    space = data.get(key)
    if not isinstance(space, dict) or space.get(":type:") != _BOX:
        raise NeedsTrust(f"{key} is not a Box space")
    shape = space.get("_shape")
    if (
        not isinstance(shape, list)
        or len(shape) != 1
        or isinstance(shape[0], bool)
        or not isinstance(shape[0], int)
        or not 0 < shape[0] <= 100_000
    ):
        raise NeedsTrust(f"{key} has no plain one-dimensional shape")
    if space.get("dtype") != "float32":
        raise NeedsTrust(f"{key} is not float32")
    low = _numbers(space.get("low"), shape[0], f"{key}.low")
    high = _numbers(space.get("high"), shape[0], f"{key}.high")
    if not np.all(low <= high):
        raise InputError(f"{key}: low above high")
    return spaces.Box(low, high, (shape[0],), np.float32)


def load_sb3(path: Path, name: str, members: dict[str, bytes]):
    """The policy network of ``path``, saved by SB3's algorithm ``name`` (``PPO``, ...),
    rebuilt from its plain data and its weights (module docstring), in evaluation mode on
    the CPU. Raises NeedsTrust when that needs unpickling, InputError when the file is
    not such a model."""
    import stable_baselines3 as sb3
    import torch

    data = _data(path, members)
    cls = getattr(sb3, name)
    policy_class = cls.policy_aliases["MlpPolicy"]
    saved = data.get("policy_class")
    init = saved.get("__init__") if isinstance(saved, dict) else None
    if (
        not isinstance(saved, dict)
        or saved.get("__module__") != policy_class.__module__
        or not isinstance(init, str)
        or not init.startswith(f"<function {policy_class.__qualname__}.__init__ ")
    ):
        raise NeedsTrust(f"its policy class is not {name}'s MlpPolicy ({policy_class.__qualname__})")
    kwargs = _policy_kwargs(data.get("policy_kwargs", {}))
    if name in _ON_POLICY:
        use_sde = data.get("use_sde", False)
        if not isinstance(use_sde, bool):
            raise InputError(f"{path}: data.use_sde: expected true or false, got {use_sde!r}")
        kwargs["use_sde"] = use_sde
    observation_space, action_space = _box(data, "observation_space"), _box(data, "action_space")
    if "policy.pth" not in members:
        raise InputError(f"{path}: not a Stable-Baselines3 model (no policy.pth weights)")
    try:
        state = torch.load(io.BytesIO(members["policy.pth"]), map_location="cpu", weights_only=True)
    except Exception as e:  # the weights-only unpickler refuses anything but tensors and containers
        first = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
        raise InputError(f"{path}: policy.pth is not a weights-only state_dict ({first[:200]})") from None
    try:
        policy = policy_class(observation_space, action_space, lambda _: 0.0, **kwargs)
        policy.load_state_dict(state, strict=True)
    except (TypeError, ValueError, RuntimeError, KeyError, AttributeError) as e:  # kwargs or tensors that do not fit
        first = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
        raise InputError(f"{path}: not a Stable-Baselines3 {name} model ({first[:200]})") from None
    policy.set_training_mode(False)
    return policy
