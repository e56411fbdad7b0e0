"""The safe agent format: reading an agent directory runs no code the files could hold.

An agent directory of card format :data:`agents.files.card_schema.CARD_FORMAT` holds::

    card.json              what the policy is (its ``policy`` entry) and how it was made
    model.safetensors      the weights: the SB3 policy's ``state_dict`` as safetensors
    obs_normalization.npz  the observation statistics, if the agent normalises (allow_pickle=False)
    learning_curve.png     the learning curve

The card's ``policy`` entry is what stable-baselines3 needs to rebuild the network::

    "policy": {"class": "ActorCriticPolicy",            # the algorithm's MlpPolicy
               "kwargs": {"net_arch": [128, 128], "activation_fn": "Tanh", ...},
               "observation_space": {"type": "Box", "shape": [18], "dtype": "float32",
                                     "low": ["-inf", ...], "high": ["inf", ...]},
               "action_space": {"type": "Box", "shape": [2], "dtype": "float32",
                                "low": [-1.0, -1.0], "high": [1.0, 1.0]}}

``kwargs`` are the policy class's constructor arguments (``_get_constructor_parameters``):
JSON values, and for the class-valued ones (``activation_fn``, ``features_extractor_class``,
``optimizer_class``) a name from a fixed list. The card's ``files`` entry holds the sha256 of
every data file. The statistics file has the arrays ``mean``, ``var`` (float64, one entry per
observation), ``count``, ``clip_obs`` and ``epsilon`` (scalars): the network sees
``clip((obs - mean) / sqrt(var + epsilon), -clip_obs, clip_obs)``, VecNormalize's formula.

:func:`save_agent` writes the files and returns the card's entries; :func:`load_agent` checks
the card's entries and the files and rebuilds the policy (``class(observation_space,
action_space, lr_schedule, **kwargs)`` and its weights): its actions are those of the saved
policy, bitwise. torch, safetensors and stable-baselines3 are imported inside functions.
"""

from __future__ import annotations

import hashlib
import importlib
import io
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from nh_envs.validation import (
    choice,
)

from .card_schema import AgentLoadError, norm_obs
from .policy_schema import (
    CLASS_ARGS,
    REBUILT,
    SPACE_DTYPES,
    check_policy_entry,
    is_json_value,
    kwarg_names,
    policy_class,
)

__all__ = [
    "WEIGHTS_FILE",
    "STATS_FILE",
    "ObsStats",
    "policy_class",
    "check_policy_entry",
    "policy_entry",
    "save_agent",
    "load_agent",
    "sha256",
]

#: the weights file of an agent directory
WEIGHTS_FILE = "model.safetensors"
#: the observation statistics of an agent directory (when the agent normalises)
STATS_FILE = "obs_normalization.npz"

_STATS_KEYS = ("mean", "var", "count", "clip_obs", "epsilon")


@dataclass(frozen=True, slots=True)
class ObsStats:
    """The observation statistics of a normalising agent (VecNormalize's ``obs_rms``)."""

    mean: np.ndarray  # running mean of each observation entry [the entry's unit]
    var: np.ndarray  # running variance of each entry [the entry's unit²]
    count: float  # samples the statistics were computed from


def sha256(data: bytes) -> str:
    """The hex sha256 digest of ``data`` (the card's ``files`` entries)."""
    return hashlib.sha256(data).hexdigest()


# --- the card's policy entry: writing ---------------------------------------------------------


def _class_name(key: str, value: Any) -> str:
    module, names = CLASS_ARGS[key]
    name = getattr(value, "__name__", repr(value))
    if name not in names or getattr(importlib.import_module(module), name, None) is not value:
        raise ValueError(
            f"policy kwargs {key}={value!r}: the safe format saves only {module}.{{{', '.join(names)}}}"
        )
    return name


def _space_entry(space: Any) -> dict[str, Any]:
    from gymnasium import spaces

    if not isinstance(space, spaces.Box):
        raise ValueError(f"the safe format saves Box spaces only, got {space!r}")
    dtype = np.dtype(space.dtype).name
    choice("space dtype", dtype, SPACE_DTYPES)

    def bounds(a: np.ndarray) -> list[Any]:
        return [float(x) if math.isfinite(x) else ("inf" if x > 0 else "-inf") for x in a.flat]

    return {
        "type": "Box",
        "shape": [int(n) for n in space.shape],
        "dtype": dtype,
        "low": bounds(np.asarray(space.low, dtype=np.float64)),
        "high": bounds(np.asarray(space.high, dtype=np.float64)),
    }


def policy_entry(policy: Any, algo: str) -> dict[str, Any]:
    """The card's ``policy`` entry of an SB3 policy of ``algo`` (module docstring)."""
    cls = policy_class(algo)
    if type(policy) is not cls:
        raise ValueError(
            f"the safe format saves {algo}'s MlpPolicy ({cls.__name__}), got {type(policy).__name__}"
        )
    names = kwarg_names(cls)
    params = policy._get_constructor_parameters()
    if "share_features_extractor" in names and hasattr(policy, "share_features_extractor"):
        params["share_features_extractor"] = bool(policy.share_features_extractor)
    kwargs: dict[str, Any] = {}
    for key, value in params.items():
        if key in REBUILT:
            continue
        if key not in names:
            raise ValueError(f"{cls.__name__} takes no argument {key!r}")
        if key in CLASS_ARGS:
            kwargs[key] = _class_name(key, value)
        elif is_json_value(value):
            kwargs[key] = _jsonable(value)
        else:
            raise ValueError(f"policy kwargs {key}={value!r}: not a JSON value")
    entry = {
        "class": cls.__name__,
        "kwargs": kwargs,
        "observation_space": _space_entry(policy.observation_space),
        "action_space": _space_entry(policy.action_space),
    }
    check_policy_entry("policy", entry, algo)
    return entry


def _jsonable(value: Any) -> Any:
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, dict):
        return {k: _jsonable(v) for k, v in value.items()}
    if isinstance(value, (np.integer, np.floating)):
        return value.item()
    return value


def _space(entry: Mapping[str, Any]) -> Any:
    from gymnasium import spaces

    dtype = np.dtype(entry["dtype"])
    shape = tuple(entry["shape"])
    low = np.array([float(x) for x in entry["low"]], dtype=dtype).reshape(shape)
    high = np.array([float(x) for x in entry["high"]], dtype=dtype).reshape(shape)
    return spaces.Box(low=low, high=high, shape=shape, dtype=dtype)


def _kwargs(entry: Mapping[str, Any]) -> dict[str, Any]:
    out = dict(entry)
    for key, (module, _) in CLASS_ARGS.items():
        if key in out:
            out[key] = getattr(importlib.import_module(module), out[key])
    return out


def build_policy(entry: Mapping[str, Any], algo: str) -> Any:
    """A freshly initialised SB3 policy of the card's (checked) ``policy`` entry."""
    from stable_baselines3.common.policies import BasePolicy

    cls = policy_class(algo)
    return cls(
        _space(entry["observation_space"]),
        _space(entry["action_space"]),
        BasePolicy._dummy_schedule,  # the learning rate: a policy that only predicts needs none
        **_kwargs(entry["kwargs"]),
    )


# --- the files ---------------------------------------------------------------------------------


def _weights_bytes(policy: Any) -> bytes:
    from safetensors.torch import save

    # cloned: safetensors refuses tensors that share memory (a shared features extractor)
    state = {k: v.detach().cpu().contiguous().clone() for k, v in policy.state_dict().items()}
    return bytes(save(state, metadata={"format": "nh-envs agent policy weights"}))


def _stats_bytes(stats: ObsStats, clip_obs: float, epsilon: float) -> bytes:
    buf = io.BytesIO()
    np.savez(
        buf,
        mean=np.asarray(stats.mean, dtype=np.float64),
        var=np.asarray(stats.var, dtype=np.float64),
        count=np.float64(stats.count),
        clip_obs=np.float64(clip_obs),
        epsilon=np.float64(epsilon),
    )
    return buf.getvalue()


def save_agent(
    directory: Path,
    policy: Any,
    algo: str,
    obs_stats: Any = None,
    clip_obs: float = 10.0,
    epsilon: float = 1e-8,
) -> dict[str, Any]:
    """Write ``policy`` (and the observation statistics ``obs_stats``, anything with ``mean``,
    ``var`` and ``count``, if given) to ``directory``; returns the card's ``policy`` and
    ``files`` entries."""
    entry = policy_entry(policy, algo)
    blobs = {WEIGHTS_FILE: _weights_bytes(policy)}
    if obs_stats is not None:
        stats = ObsStats(
            np.asarray(obs_stats.mean), np.asarray(obs_stats.var), float(obs_stats.count)
        )
        blobs[STATS_FILE] = _stats_bytes(stats, clip_obs, epsilon)
    directory.mkdir(parents=True, exist_ok=True)
    for name, data in blobs.items():
        (directory / name).write_bytes(data)
    return {"policy": entry, "files": {name: sha256(data) for name, data in blobs.items()}}


def _read(directory: Path, name: str, files: Mapping[str, str], what: str) -> bytes:
    path = directory / name
    if not path.is_file():
        raise AgentLoadError(f"{path}: missing ({what})")
    data = path.read_bytes()
    if sha256(data) != files[name]:
        raise AgentLoadError(
            f"{path}: corrupt (its sha256 is not the one card.json records in 'files')"
        )
    return data


def _load_weights(path: Path, data: bytes, policy: Any) -> None:
    import torch
    from safetensors.torch import load

    try:
        state = load(data)
    except Exception as exc:  # safetensors raises its own error type for a damaged file
        raise AgentLoadError(f"{path}: corrupt ({type(exc).__name__}: {exc})") from None
    want = policy.state_dict()
    missing, extra = sorted(set(want) - set(state)), sorted(set(state) - set(want))
    if missing or extra:
        raise AgentLoadError(
            f"{path}: the weights do not fit the card's policy (missing {missing}, "
            f"unexpected {extra})"
        )
    for key, t in want.items():
        if tuple(state[key].shape) != tuple(t.shape) or state[key].dtype != t.dtype:
            raise AgentLoadError(
                f"{path}: weight {key!r} is {state[key].dtype} {tuple(state[key].shape)}, the "
                f"card's policy has {t.dtype} {tuple(t.shape)}"
            )
    with torch.no_grad():
        policy.load_state_dict(state, strict=True)


def _load_stats(path: Path, data: bytes, n_obs: tuple[int, ...]) -> tuple[ObsStats, float, float]:
    try:
        with np.load(io.BytesIO(data), allow_pickle=False) as z:
            if sorted(z.files) != sorted(_STATS_KEYS):
                raise ValueError(f"holds {sorted(z.files)}, expected {sorted(_STATS_KEYS)}")
            arrays = {k: z[k] for k in _STATS_KEYS}
    except Exception as exc:  # not an npz, an object (pickled) array, a damaged zip
        raise AgentLoadError(f"{path}: corrupt ({type(exc).__name__}: {exc})") from None
    for key, a in arrays.items():
        if a.dtype.kind != "f" or not np.all(np.isfinite(a)):
            raise AgentLoadError(f"{path}: {key} must hold finite floats, got {a.dtype} {a!r}")
        want = n_obs if key in ("mean", "var") else ()
        if a.shape != want:
            raise AgentLoadError(f"{path}: {key} has shape {a.shape}, expected {want or 'scalar'}")
    if np.any(arrays["var"] < 0) or arrays["clip_obs"] <= 0 or arrays["epsilon"] <= 0:
        raise AgentLoadError(f"{path}: var must be >= 0 and clip_obs, epsilon > 0")
    stats = ObsStats(arrays["mean"], arrays["var"], float(arrays["count"]))
    return stats, float(arrays["clip_obs"]), float(arrays["epsilon"])


def load_agent(
    directory: Path, card: Mapping[str, Any], device: str = "cpu"
) -> tuple[Any, ObsStats | None, float, float]:
    """The policy of a checked safe-format card (:func:`agents.files.card_schema.read_card`) and
    its observation statistics, ``clip_obs`` and ``epsilon`` (``None, 10, 1e-8`` if the agent
    does not normalise)."""
    files = card["files"]
    expected = [WEIGHTS_FILE] + ([STATS_FILE] if norm_obs(card) else [])
    if sorted(files) != sorted(expected):
        raise AgentLoadError(
            f"{directory / 'card.json'}: files must list {expected} (the card's normalize "
            f"says the observations are {'' if norm_obs(card) else 'not '}normalised), "
            f"got {sorted(files)}"
        )
    try:
        policy = build_policy(card["policy"], card["algo"])
    except (TypeError, ValueError, KeyError) as exc:
        raise AgentLoadError(
            f"{directory / 'card.json'}: policy cannot be built ({type(exc).__name__}: {exc})"
        ) from None
    weights = directory / WEIGHTS_FILE
    _load_weights(weights, _read(directory, WEIGHTS_FILE, files, "the policy's weights"), policy)
    policy.to(device)
    policy.set_training_mode(False)
    if not norm_obs(card):
        return policy, None, 10.0, 1e-8
    data = _read(directory, STATS_FILE, files, "the card says observations are normalised")
    stats, clip_obs, eps = _load_stats(
        directory / STATS_FILE, data, tuple(policy.observation_space.shape)
    )
    return policy, stats, clip_obs, eps
