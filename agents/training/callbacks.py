"""The callbacks of a training run: the periodic evaluation and SB3's checkpoints.

:class:`PeriodicEval` evaluates the current policy every ``eval.freq`` env steps on held-out
seeds (:func:`agents.training.evaluation.evaluate_scenarios`), appends the result to the run's
evaluation history (the card's ``eval_history``), logs three metrics per scenario and calls
``on_eval(timesteps, metrics)`` if given (``nh-envs sweep`` reports them to Ray Tune).
:func:`make_callbacks` returns it and, if ``checkpoint_freq`` is set, SB3's
``CheckpointCallback``. This module imports stable-baselines3.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from stable_baselines3.common.callbacks import BaseCallback, CheckpointCallback

from .config import AgentConfig
from .evaluation import evaluate_scenarios, snapshot_policy

__all__ = ["PeriodicEval", "make_callbacks", "LOGGED_METRICS"]

#: the evaluation metrics logged per scenario (``eval/<scenario>/<metric>``)
LOGGED_METRICS = ("rmse_pos_ss", "torque_rate", "failed")


class PeriodicEval(BaseCallback):
    """Evaluates the current policy every ``cfg.eval.freq`` env steps on held-out seeds
    (``freq`` 0: never; the final evaluation is the trainer's)."""

    def __init__(
        self,
        venv: Any,
        cfg: AgentConfig,
        env_id: str,
        env_kwargs: Mapping[str, Any],
        task: str,
        history: list[dict[str, Any]],
        on_eval: Callable[[int, dict[str, dict[str, float]]], Any] | None = None,
    ) -> None:
        super().__init__()
        self.venv = venv  # the training envs (their normalisation statistics)
        self.cfg = cfg
        self.env_id = env_id
        self.env_kwargs = env_kwargs  # the training kwargs, under each scenario's overrides
        self.task = task
        self.history = history  # {"timesteps": ..., "metrics": {scenario: row}} per evaluation
        self.freq = cfg.eval.freq  # env steps between evaluations
        self.next_at = self.freq
        self.on_eval = on_eval  # called with (timesteps, metrics) after each evaluation

    def _on_step(self) -> bool:
        if self.freq and self.num_timesteps >= self.next_at:
            self.next_at += self.freq
            pol = snapshot_policy(self.model, self.venv, self.cfg, self.task, "eval")
            res = evaluate_scenarios(pol, self.env_id, self.env_kwargs, self.cfg.eval)
            self.history.append({"timesteps": int(self.num_timesteps), "metrics": res})
            for sc, row in res.items():
                for k in LOGGED_METRICS:
                    self.logger.record(f"eval/{sc}/{k}", row[k])
            if self.on_eval is not None:
                self.on_eval(int(self.num_timesteps), res)
        return True


def make_callbacks(
    venv: Any,
    cfg: AgentConfig,
    env_id: str,
    env_kwargs: Mapping[str, Any],
    task: str,
    *,
    checkpoint_dir: Path,
    history: list[dict[str, Any]],
    on_eval: Callable[[int, dict[str, dict[str, float]]], Any] | None = None,
) -> list[BaseCallback]:
    """The periodic evaluation (``on_eval(timesteps, metrics)`` after each one) and, if
    ``cfg.checkpoint_freq``, checkpoints every that many env steps (``model_<steps>_steps.zip``
    and the ``VecNormalize`` statistics)."""
    callbacks: list[BaseCallback] = [
        PeriodicEval(venv, cfg, env_id, env_kwargs, task, history, on_eval)
    ]
    if cfg.checkpoint_freq:
        callbacks.append(
            CheckpointCallback(
                save_freq=max(cfg.checkpoint_freq // cfg.n_envs, 1),  # in vector steps
                save_path=str(checkpoint_dir),
                name_prefix="model",
                save_vecnormalize=cfg.normalize.enabled,
            )
        )
    return callbacks
