"""The pickle-based agent files, loaded only when trusted: ``model.zip`` and ``vecnormalize.pkl``.

stable-baselines3's ``model.zip`` holds cloudpickled objects (its ``data`` entry) and torch
files, and ``VecNormalize.save`` writes a plain pickle: reading either runs any code the file
holds. This module is the only one of nh-envs that unpickles an agent file, and it does so only
when asked with ``trust_pickle=True`` (``nh-envs eval/play --trust-pickle``), with an
:class:`UnsafeAgentWarning`:

* :func:`load_legacy` reads an agent directory of card format
  :data:`agents.files.card_schema.LEGACY_CARD_FORMAT` (what ``nh-envs train`` wrote before the safe
  format);
* :func:`agents.files.export.export` (built on it) converts a trusted SB3 model directory to the
  safe format (``nh-envs export SRC --out DIR``).
"""

from __future__ import annotations

import pickle
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from ..training.algorithms import ALGOS, algo_class
from .card_schema import (
    AgentLoadError,
    norm_obs,
)

__all__ = [
    "MODEL_FILE",
    "VECNORMALIZE_FILE",
    "PICKLE_RISK",
    "UnsafeAgentWarning",
    "refusal",
    "load_legacy",
    "algo_of",
]

#: stable-baselines3's model file (pickle-based)
MODEL_FILE = "model.zip"
#: VecNormalize's statistics (a pickle)
VECNORMALIZE_FILE = "vecnormalize.pkl"
#: the learning curve beside an agent (copied by the export)
CURVE_FILE = "learning_curve.png"
#: what loading a pickle-based file risks (the warnings, the errors and the CLI's help say it)
PICKLE_RISK = (
    "unpickling runs any code the file holds (arbitrary code execution): "
    "only load pickle-based files you trust"
)


class UnsafeAgentWarning(UserWarning):
    """A pickle-based agent file is being loaded (``trust_pickle=True``)."""


def refusal(path: Path, export_hint: str = "") -> AgentLoadError:
    """The error for a pickle-based agent file loaded without ``trust_pickle``."""
    hint = export_hint or "nh-envs export SRC --out DIR"
    return AgentLoadError(
        f"{path}: a pickle-based agent file (stable-baselines3's model.zip, vecnormalize.pkl); "
        f"refused, since {PICKLE_RISK}. If you trust it, load it with trust_pickle=True "
        f"(nh-envs eval/play --trust-pickle), or convert it once to the safe format ({hint})"
    )


def _warn(path: Path) -> None:
    warnings.warn(
        f"loading the pickle-based agent {path} (trust_pickle=True): {PICKLE_RISK}",
        UnsafeAgentWarning,
        stacklevel=4,  # the caller of agents.load
    )


def _load_model(model_path: Path, algo: str, device: str) -> Any:
    if not model_path.is_file():
        raise AgentLoadError(f"{model_path}: missing (the SB3 model of the agent)")
    try:
        # off-policy models would allocate their replay buffer: a prediction needs none
        custom = {} if algo == "ppo" else {"buffer_size": 1}
        return algo_class(algo).load(str(model_path), device=device, custom_objects=custom)
    except Exception as exc:  # SB3 raises many types for a damaged zip
        raise AgentLoadError(
            f"{model_path}: corrupt or incompatible ({type(exc).__name__}: {exc})"
        ) from None


def _load_vecnormalize(vn_path: Path, n_obs: int) -> tuple[Any, float, float]:
    if not vn_path.is_file():
        raise AgentLoadError(f"{vn_path}: missing (the card says observations are normalised)")
    try:
        with vn_path.open("rb") as fh:
            vn = pickle.load(fh)
        obs_rms, clip_obs, eps = vn.obs_rms, float(vn.clip_obs), float(vn.epsilon)
        n = int(np.asarray(obs_rms.mean).shape[-1])
    except Exception as exc:
        raise AgentLoadError(f"{vn_path}: corrupt ({type(exc).__name__}: {exc})") from None
    if n != n_obs:
        raise AgentLoadError(f"{vn_path}: statistics for {n} observations, the model reads {n_obs}")
    return obs_rms, clip_obs, eps


def load_legacy(
    directory: Path, card: dict[str, Any], device: str = "cpu", *, warn: bool = True
) -> tuple[Any, Any, float, float]:
    """The policy of a pickle-based agent directory (UNPICKLES its files: module docstring)
    and its observation statistics, ``clip_obs`` and ``epsilon``."""
    if warn:
        _warn(directory)
    model = _load_model(directory / MODEL_FILE, card["algo"], device)
    if not norm_obs(card):
        return model.policy, None, 10.0, 1e-8
    n_obs = int(model.observation_space.shape[0])
    obs_rms, clip_obs, eps = _load_vecnormalize(directory / VECNORMALIZE_FILE, n_obs)
    return model.policy, obs_rms, clip_obs, eps


def algo_of(model_path: Path) -> str:
    """The algorithm id of an SB3 model.zip, from its policy class (UNPICKLES the file)."""
    from stable_baselines3.common.save_util import load_from_zip_file

    try:
        data, _, _ = load_from_zip_file(str(model_path), load_data=True, device="cpu")
    except Exception as exc:
        raise AgentLoadError(f"{model_path}: corrupt ({type(exc).__name__}: {exc})") from None
    cls = (data or {}).get("policy_class")
    for algo in ALGOS:
        if cls is algo_class(algo).policy_aliases["MlpPolicy"]:
            return algo
    raise AgentLoadError(
        f"{model_path}: policy class {cls!r} is not the MlpPolicy of one of {list(ALGOS)}"
    )
