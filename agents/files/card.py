"""What a training run leaves beside the model: ``card.json`` and ``learning_curve.png``.

The card (format :data:`agents.files.card_schema.CARD_FORMAT`, read back and checked by
:func:`agents.files.card_schema.read_card`)
records the command line, the seed, the timesteps, the wall and CPU time, the package
versions, the full config (hyperparameters, env kwargs, the randomization ranges), the final
evaluation metrics, the baselines' metrics on the same episodes, the evaluation history and the
training episodes' returns. :class:`RunResult` is what a finished run hands to
:func:`write_card` and :func:`plot_learning_curve`.
"""

from __future__ import annotations

import dataclasses
import json
import os
import platform
import shlex
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..training.config import AgentConfig, TrainArgs, jsonable
from .card_schema import CARD_FORMAT

__all__ = ["RunResult", "card_of", "write_card", "plot_learning_curve", "versions"]

#: {scenario: {metric: mean over the episodes}} (agents.training.evaluation.evaluate_scenarios)
Metrics = dict[str, dict[str, float]]


@dataclass(frozen=True, slots=True)
class RunResult:
    """A finished training run: what its card records."""

    args: TrainArgs  # the run's arguments (env id, seed, config file)
    cfg: AgentConfig  # the effective config (file + command line)
    name: str  # the agent's name
    argv: list[str]  # the command line after ``nh-envs train``
    task: str  # the env's task
    env_kwargs: dict[str, Any]  # the training envs' kwargs
    randomize: Any  # the training envs' randomization ranges (None: not randomized)
    timesteps: int  # env steps trained (all envs together)
    wall_time: float  # training wall time [s]
    cpu_time: float  # this process's CPU time in training [s] (the envs run in-process)
    load_start: float  # the machine's 1-minute load average when training started
    eval_wall_time: float  # wall time of the final evaluation [s]
    final: Metrics  # the trained policy's final evaluation
    compare: dict[str, Metrics]  # baseline name -> its evaluation on the same episodes
    history: list[dict[str, Any]]  # {"timesteps", "metrics"} of every evaluation
    monitor_rows: list[tuple[int, float]]  # (env steps at the episode's end, return)


def versions() -> dict[str, str]:
    """The versions of the packages a model depends on (the card's ``versions``)."""
    import gymnasium
    import stable_baselines3
    import torch

    import nh_envs

    return {
        "nh_envs": nh_envs.__version__,
        "stable_baselines3": stable_baselines3.__version__,
        "torch": torch.__version__,
        "gymnasium": gymnasium.__version__,
        "numpy": np.__version__,
        "python": platform.python_version(),
    }


def _residual_entry(run: RunResult) -> dict[str, Any] | None:
    """The card's ``residual``: the config's, with the envelope of the training envs (their
    nominal robot and step: :func:`agents.wrappers.residual.envelope_of`)."""
    if run.cfg.residual is None:
        return None
    from ..wrappers.residual import envelope_of

    envelope = envelope_of(run.args.env, run.env_kwargs)
    return jsonable({**dataclasses.asdict(run.cfg.residual), "envelope": envelope})


def card_of(run: RunResult, saved: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The card of a run (a JSON object; the load average at the end and ``created`` are now);
    ``saved``: the entries of the saved agent files (:func:`agents.files.safe_format.save_agent`:
    ``policy`` and ``files``)."""
    import torch

    cfg, args, nz = run.cfg, run.args, run.cfg.normalize
    return {
        "format": CARD_FORMAT,
        "name": run.name,
        "command": "nh-envs train " + shlex.join(run.argv),
        "algo": cfg.algo,
        "env_id": args.env,
        "task": run.task,
        "env_kwargs": jsonable(run.env_kwargs),
        "randomize": jsonable(run.randomize),
        "residual": _residual_entry(run),
        "seed": args.seed,
        "timesteps": run.timesteps,
        "n_envs": cfg.n_envs,
        "wall_time_s": round(run.wall_time, 1),
        "cpu_time_s": round(run.cpu_time, 1),  # this process's CPU time (the envs run in-process)
        # the machine's 1-minute load average at the start and the end of training (wall time
        # on a shared machine exceeds the CPU time when the load is above the core count)
        "load_average": [round(run.load_start, 2), round(os.getloadavg()[0], 2)],
        "cpu_count": os.cpu_count(),
        "steps_per_second": round(run.timesteps / max(run.wall_time, 1e-9), 1),
        "eval_wall_time_s": round(run.eval_wall_time, 1),
        "torch_threads": torch.get_num_threads(),
        "normalize": jsonable(dataclasses.asdict(nz)) if nz.enabled else {"norm_obs": False},
        **dict(saved or {}),
        "config": cfg.to_dict(),
        "config_file": None if args.config is None else str(args.config),
        "versions": versions(),
        "eval_seeds": [cfg.eval.seed, cfg.eval.seed + cfg.eval.episodes - 1],
        "final_eval": jsonable(run.final),
        "baseline_eval": jsonable(run.compare),
        "eval_history": jsonable(run.history),
        "train_episodes": [[t, round(r, 2)] for t, r in run.monitor_rows],  # (env steps, return)
        "created": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
    }


def write_card(path: Path, run: RunResult, saved: Mapping[str, Any] | None = None) -> None:
    """Write the run's card to ``path`` (``card.json``; ``saved``: see :func:`card_of`)."""
    path.write_text(json.dumps(card_of(run, saved), indent=2) + "\n")


def plot_learning_curve(
    path: Path,
    monitor_rows: Sequence[tuple[int, float]],
    history: Sequence[dict[str, Any]],
    title: str,
    compare: Mapping[str, Mapping[str, Mapping[str, float]]] | None = None,
) -> None:
    """Episode return against timesteps, and the evaluation's steady-state error (dashed: the
    comparison baselines on the same episodes)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(8, 3), dpi=80)
    if monitor_rows:
        t = np.array([r[0] for r in monitor_rows], dtype=float)
        r = np.array([r[1] for r in monitor_rows], dtype=float)
        axes[0].plot(t, r, ".", ms=2, alpha=0.3, color="C0")
        k = max(1, len(r) // 30)
        if len(r) >= k:
            smooth = np.convolve(r, np.ones(k) / k, mode="valid")
            axes[0].plot(t[k - 1 :], smooth, color="C0")
    axes[0].set_xlabel("env steps")
    axes[0].set_ylabel("training episode return")
    if history:
        ts = [h["timesteps"] for h in history]
        for i, sc in enumerate(history[0]["metrics"]):
            ys = [h["metrics"][sc]["rmse_pos_ss"] * 1000 for h in history]
            axes[1].plot(ts, ys, "o-", color=f"C{i}", label=sc)
            for b, res in (compare or {}).items():
                if sc in res:
                    axes[1].axhline(
                        res[sc]["rmse_pos_ss"] * 1000,
                        color=f"C{i}",
                        ls="--",
                        lw=0.8,
                        label=f"{b}: {sc}",
                    )
        axes[1].set_yscale("log")
        axes[1].legend(fontsize=7)
    axes[1].set_xlabel("env steps")
    axes[1].set_ylabel("eval rmse_pos_ss [mm]")
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
