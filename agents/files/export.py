"""``nh-envs export``: convert a trusted stable-baselines3 model directory to the safe format.

:func:`export` UNPICKLES its source (:mod:`agents.files.legacy`: ``model.zip`` [+
``vecnormalize.pkl``] [+ ``card.json``]), writes the safe format (:mod:`agents.files.safe_format`) and
checks that the exported agent acts exactly as the original before it moves the files in.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from .card_schema import CARD_FILE, CARD_FORMAT, LEGACY_CARD_FORMAT, AgentLoadError, read_card
from .legacy import CURVE_FILE, MODEL_FILE, VECNORMALIZE_FILE, algo_of, load_legacy
from .load import AgentPolicy, load
from .safe_format import save_agent

__all__ = ["export"]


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
        "algo": algo_of(src / MODEL_FILE),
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
    :data:`agents.files.card_schema.CARD_FORMAT`), ``model.safetensors``, ``obs_normalization.npz``
    (if the agent normalises) and SRC's learning curve; an existing card in ``out`` is
    replaced only with ``overwrite``. Returns ``out``.
    """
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
