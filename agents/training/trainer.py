"""Training SB3 agents on nh-envs: ``train(TrainArgs(...))`` (and ``nh-envs train``).

One run trains one of stable-baselines3's PPO, SAC or TD3 **as it is**
(:mod:`agents.training.algorithms`) on ``n_envs`` in-process envs (:mod:`agents.training.envs`: nh-envs'
native vector env through :class:`agents.wrappers.vec_env.NativeVecEnv`, or a ``DummyVecEnv`` of
``gym.make(env_id, **env_kwargs)``, each in a ``Monitor``, as the config's ``vec_env`` says,
with ``VecNormalize`` when the config asks for it), with SB3's progress bar, a periodic
evaluation through :func:`nh_envs.evaluation.evaluate` on held-out seeds and checkpoints
(:mod:`agents.training.callbacks`), optional TensorBoard (``--tensorboard [DIR]``), and writes to
``--out``::

    card.json  model.safetensors  [obs_normalization.npz]  learning_curve.png
    [checkpoints/]  [tb/]

the final agent in the safe format (:mod:`agents.files.safe_format`: reading it runs no code); the
checkpoints are SB3's own pickle-based ``model_<steps>_steps.zip`` (+ VecNormalize), kept for
resuming a run.

The arguments and the YAML configs are :mod:`agents.training.config`; the card and the plot
:mod:`agents.files.card`. The same seed and config give the same model (tested on a short run).
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from ..files.card import RunResult, plot_learning_curve, write_card
from ..wrappers.residual import zero_action_mean
from .algorithms import build_model
from .config import AgentConfig, TrainArgs, resolve_run
from .envs import make_training_venv, monitor_rows, training_randomize
from .evaluation import evaluate_scenarios, snapshot_policy

__all__ = ["train", "TrainArgs"]


def train(
    args: TrainArgs, on_eval: Callable[[int, dict[str, dict[str, float]]], Any] | None = None
) -> Path:
    """Run one training (module docstring); returns the output directory.

    ``on_eval(timesteps, metrics)`` is called after each periodic evaluation with its
    ``{scenario: {metric: mean}}`` (:mod:`agents.training.sweep` reports them to Ray Tune)."""
    import torch
    from stable_baselines3.common.utils import set_random_seed

    from .callbacks import make_callbacks

    torch.set_num_threads(1)
    cfg, env_kwargs, task = resolve_run(args)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    name = args.name or out.resolve().name
    tb = _tensorboard_dir(args, out)

    set_random_seed(args.seed)
    gamma = float(cfg.hyperparams.get("gamma", 0.99))
    venv = make_training_venv(args.env, env_kwargs, cfg, gamma)
    model = build_model(cfg, venv, args.seed, tb)
    if cfg.residual is not None:  # the untrained residual agent is its baseline (residual.py)
        zero_action_mean(model)
    history: list[dict[str, Any]] = []
    ckdir = Path(args.checkpoint_dir) if args.checkpoint_dir else out / "checkpoints"
    callbacks = make_callbacks(
        venv,
        cfg,
        args.env,
        env_kwargs,
        task,
        checkpoint_dir=ckdir,
        history=history,
        on_eval=on_eval,
    )

    load_start = os.getloadavg()[0]
    t0, c0 = time.perf_counter(), time.process_time()
    model.learn(total_timesteps=cfg.timesteps, callback=callbacks, progress_bar=args.progress_bar)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    saved = _save(model, venv, cfg, out)

    t1 = time.perf_counter()
    final, compare = _final_evaluation(model, venv, cfg, args.env, env_kwargs, task, name)
    eval_wall = time.perf_counter() - t1
    history.append({"timesteps": int(model.num_timesteps), "metrics": final})
    run = RunResult(
        args=args,
        cfg=cfg,
        name=name,
        argv=list(args.argv) if args.argv is not None else sys.argv[1:],
        task=task,
        env_kwargs=env_kwargs,
        randomize=training_randomize(venv),
        timesteps=int(model.num_timesteps),
        wall_time=wall,
        cpu_time=cpu,
        load_start=load_start,
        eval_wall_time=eval_wall,
        final=final,
        compare=compare,
        history=history,
        monitor_rows=monitor_rows(venv),
    )
    write_card(out / "card.json", run, saved)
    title = f"{name}: {cfg.algo} on {args.env}, seed {args.seed}"
    plot_learning_curve(out / "learning_curve.png", run.monitor_rows, history, title, compare)
    venv.close()
    return out


def _tensorboard_dir(args: TrainArgs, out: Path) -> str | None:
    """The TensorBoard directory (``--tensorboard DIR``, or ``<out>/tb``) if the run logs
    there (the tensorboard package must then be installed)."""
    if args.tensorboard is False:
        return None
    try:
        import tensorboard  # noqa: F401
    except ImportError:
        raise ImportError(
            "--tensorboard needs the tensorboard package: pip install tensorboard"
        ) from None
    return str(out / "tb") if args.tensorboard is True else str(args.tensorboard)


def _save(model: Any, venv: Any, cfg: AgentConfig, out: Path) -> dict[str, Any]:
    """The trained agent in the safe format: ``model.safetensors`` and, if the run normalises
    observations, ``obs_normalization.npz``; returns the card's entries for them."""
    from ..files.safe_format import save_agent

    if cfg.normalize.enabled and cfg.normalize.norm_obs:
        return save_agent(
            out, model.policy, cfg.algo, venv.obs_rms, float(venv.clip_obs), float(venv.epsilon)
        )
    return save_agent(out, model.policy, cfg.algo)


def _final_evaluation(
    model: Any,
    venv: Any,
    cfg: AgentConfig,
    env_id: str,
    env_kwargs: dict[str, Any],
    task: str,
    name: str,
) -> tuple[dict[str, dict[str, float]], dict[str, dict[str, dict[str, float]]]]:
    """The trained policy's evaluation, and the comparison baselines' on the same seeds."""
    pol = snapshot_policy(model, venv, cfg, task, name)
    final = evaluate_scenarios(pol, env_id, env_kwargs, cfg.eval)
    compare = {b: evaluate_scenarios(b, env_id, env_kwargs, cfg.eval) for b in cfg.eval.baselines}
    return final, compare
