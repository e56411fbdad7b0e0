"""Evaluating an agent while and after it trains: held-out seeds, named scenarios, baselines.

:func:`snapshot_policy` freezes the current network and normalisation statistics into an
:class:`agents.files.load.AgentPolicy` (what ``agents.load`` returns for the saved run);
:func:`evaluate_scenarios` runs a policy through :func:`nh_envs.evaluation.evaluate` on each
scenario of :class:`agents.training.config.EvalConfig` (episode k seeded ``eval.seed + k``, never a
training seed) and averages the episodes' metrics.
"""

from __future__ import annotations

import copy
import dataclasses
import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from ..files.load import AgentPolicy, clone_policy
from .config import AgentConfig, EvalConfig

__all__ = ["snapshot_policy", "evaluate_scenarios", "SUMMARY_KEYS"]


def snapshot_policy(model: Any, venv: Any, cfg: AgentConfig, task: str, name: str) -> AgentPolicy:
    """The current policy as a standalone :class:`AgentPolicy` (a copy of the network and of
    the normalisation statistics: cheap to deep-copy, as the evaluator does per episode)."""
    obs_rms, clip_obs, eps = None, 10.0, 1e-8
    if cfg.normalize.enabled and cfg.normalize.norm_obs:
        obs_rms = copy.deepcopy(venv.obs_rms)
        clip_obs, eps = float(venv.clip_obs), float(venv.epsilon)
    residual = None if cfg.residual is None else dataclasses.asdict(cfg.residual)
    return AgentPolicy(
        clone_policy(model.policy),
        obs_rms,
        clip_obs,
        eps,
        name=name,
        tasks=(task,),
        residual=residual,
        card={"config": {"features": cfg.features}},  # wrap_env adds the feature wrapper
    )


def _merge(base: Mapping[str, Any], over: Mapping[str, Any]) -> dict[str, Any]:
    out = dict(base)
    for k, v in over.items():
        out[k] = v
    return out


#: the metrics averaged per scenario (the card's ``final_eval``, ``eval_history``)
SUMMARY_KEYS = (
    "rmse_pos_ss",
    "rmse_pos",
    "max_pos",
    "rmse_heading",
    "torque_rate",
    "effort",
    "saturation",
    "peak_slip",
    "success",
    "failed",
)


def evaluate_scenarios(
    policy: Any, env_id: str, train_kwargs: Mapping[str, Any], ev: EvalConfig
) -> dict[str, dict[str, float]]:
    """Mean metrics per evaluation scenario (``nh_envs.evaluation.evaluate``, held-out seeds);
    ``policy`` is a policy or a baseline's name."""
    from nh_envs.evaluation import evaluate

    if isinstance(policy, str):
        from baselines.plugin import BaselineFactory

        policy = BaselineFactory(policy)

    out: dict[str, dict[str, float]] = {}
    for name, over in ev.scenarios.items():
        kw = _merge(train_kwargs, over or {})
        kw = {k: v for k, v in kw.items() if v is not None or k != "randomize"}
        res = evaluate(
            policy,
            env_id,
            kw,
            episodes=ev.episodes,
            seed=ev.seed,
            n_jobs=1,
            keep_series=False,
            scenario=name,
        )
        rows = res.metrics()
        row = {k: float(np.mean([r[k] for r in rows])) if rows else math.nan for k in SUMMARY_KEYS}
        row["episodes"] = float(len(rows))
        out[name] = row
    return out
