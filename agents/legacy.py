"""The pickle-based agent files, loaded only when trusted: ``model.zip`` and ``vecnormalize.pkl``.

stable-baselines3's ``model.zip`` holds cloudpickled objects (its ``data`` entry) and torch
files, and ``VecNormalize.save`` writes a plain pickle: reading either runs any code the file
holds. This module is the only one of nh-envs that unpickles an agent file, and it does so only
when asked with ``trust_pickle=True`` (``nh-envs eval/play --trust-pickle``), with an
:class:`UnsafeAgentWarning`:

* :func:`load_legacy` reads an agent directory of card format
  :data:`agents.card_schema.LEGACY_CARD_FORMAT` (what ``nh-envs train`` wrote before the safe
  format);
* :func:`export` converts a trusted SB3 model directory (``model.zip`` [+ ``vecnormalize.pkl``]
  [+ ``card.json``]) to the safe format (:mod:`agents.safe_format`) and checks that the
  exported agent acts exactly as the original (``nh-envs export SRC --out DIR``).
"""

from __future__ import annotations

import json
import os
import pickle
import shutil
import tempfile
import time
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from .algorithms import ALGOS, algo_class
from .card_schema import (
    CARD_FILE,
    CARD_FORMAT,
    LEGACY_CARD_FORMAT,
    AgentLoadError,
    norm_obs,
    read_card,
)

__all__ = [
    "MODEL_FILE",
    "VECNORMALIZE_FILE",
    "PICKLE_RISK",
    "UnsafeAgentWarning",
    "refusal",
    "load_legacy",
    "export",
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


def _algo_of(model_path: Path) -> str:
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


def _source_card(src: Path, env_id: str | None) -> dict[str, Any]:
    """SRC's card, or (without one) a card made from ``env_id`` and the model's algorithm."""
    if (src / CARD_FILE).is_file():
        card = read_card(src)
        if card["format"] != LEGACY_CARD_FORMAT:
            raise AgentLoadError(f"{src}: already in the safe format (card format {CARD_FORMAT})")
        if env_id is not None and env_id != card["env_id"]:
            raise AgentLoadError(f"{src}: its card says env {card['env_id']!r}, not {env_id!r}")
        return dict(card)
    if env_id is None:
        raise AgentLoadError(
            f"{src}: no {CARD_FILE}; give the env the model was trained on (--env ID)"
        )
    import nh_envs

    if env_id not in nh_envs.ENV_IDS:
        raise AgentLoadError(f"unknown env id {env_id!r}; choose one of {sorted(nh_envs.ENV_IDS)}")
    from .card import versions

    return {
        "format": LEGACY_CARD_FORMAT,
        "name": src.resolve().name,
        "algo": _algo_of(src / MODEL_FILE),
        "env_id": env_id,
        "task": str(nh_envs.ENV_IDS[env_id]["task"]),
        "residual": None,
        "normalize": {"norm_obs": (src / VECNORMALIZE_FILE).is_file()},
        "versions": versions(),
    }


def _check_same_actions(original: Any, exported: Any, n_obs: int) -> None:
    """The exported agent's deterministic actions equal the original's, bitwise."""
    rng = np.random.default_rng(0)
    mean = np.zeros(n_obs) if original.obs_rms is None else np.asarray(original.obs_rms.mean)
    scale = np.ones(n_obs) if original.obs_rms is None else np.sqrt(original.obs_rms.var)
    obs = mean + scale * 2.0 * rng.standard_normal((256, n_obs))
    a, b = original.predict(obs)[0], exported.predict(obs)[0]
    if not np.array_equal(a, b):
        raise AgentLoadError(
            f"the exported agent acts differently (max difference {np.max(np.abs(a - b))}); "
            "nothing is trustworthy about this export: please report it"
        )


def export(
    src: str | Path, out: str | Path, *, overwrite: bool = False, env_id: str | None = None
) -> Path:
    """Convert a trusted SB3 model directory (or its model.zip) to the safe format in ``out``.

    It UNPICKLES ``src`` (module docstring): run it only on files you trust. ``out`` gets
    ``card.json`` (SRC's card with the ``policy`` and ``files`` entries, format
    :data:`agents.card_schema.CARD_FORMAT`), ``model.safetensors``, ``obs_normalization.npz``
    (if the agent normalises) and SRC's learning curve; an existing card in ``out`` is
    replaced only with ``overwrite``. Returns ``out``.
    """
    from .load import AgentPolicy, load
    from .safe_format import save_agent

    src_dir = Path(src)
    if src_dir.is_file() and src_dir.name in (MODEL_FILE, CARD_FILE):
        src_dir = src_dir.parent
    if not (src_dir / MODEL_FILE).is_file():
        raise AgentLoadError(f"{src_dir}: no {MODEL_FILE} (a stable-baselines3 model directory)")
    out_dir = Path(out)
    if (out_dir / CARD_FILE).exists() and not overwrite:
        raise AgentLoadError(f"{out_dir / CARD_FILE}: exists; pass overwrite=True (--overwrite)")
    card = _source_card(src_dir, env_id)
    policy, obs_rms, clip_obs, eps = load_legacy(src_dir, card, warn=False)
    out_dir.parent.mkdir(parents=True, exist_ok=True)
    # written and checked in a scratch directory beside ``out``, then moved in: a failed export
    # leaves ``out`` as it was
    with tempfile.TemporaryDirectory(dir=out_dir.parent, prefix=".export-") as tmp:
        scratch = Path(tmp)
        entries = save_agent(scratch, policy, card["algo"], obs_rms, clip_obs, eps)
        card.update(format=CARD_FORMAT, **entries)
        card["exported"] = {
            "from": [f for f in (MODEL_FILE, VECNORMALIZE_FILE) if (src_dir / f).is_file()],
            "created": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        }
        (scratch / CARD_FILE).write_text(json.dumps(card, indent=2) + "\n", encoding="utf-8")
        if (src_dir / CURVE_FILE).is_file():
            shutil.copyfile(src_dir / CURVE_FILE, scratch / CURVE_FILE)
        original = AgentPolicy(policy, obs_rms, clip_obs, eps, card=card)
        _check_same_actions(original, load(scratch), int(policy.observation_space.shape[0]))
        out_dir.mkdir(exist_ok=True)
        for f in sorted(scratch.iterdir()):
            os.replace(f, out_dir / f.name)
    return out_dir
