"""``nh-envs train``: the command line of :func:`agents.training.train`.

    nh-envs train --algo ppo|sac|td3 --env ID [--env-kwargs JSON] [--config YAML]
                  [--timesteps N] [--seed S] [--out DIR] [--n-envs N] [--eval-freq N]
                  [--eval-episodes N] [--residual BASELINE] [--residual-scale X]
                  [--checkpoint-freq N] [--checkpoint-dir DIR] [--tensorboard [DIR]]
                  [--no-progress]

``python -m agents.cli ...`` runs the same thing. The command line is recorded in the card.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from typing import TYPE_CHECKING

from .algorithms import ALGOS

if TYPE_CHECKING:
    from .config import TrainArgs

__all__ = ["main_train", "build_parser", "parse_train_args"]


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="nh-envs train",
        description="Train a stable-baselines3 agent (PPO, SAC, TD3) on an nh-envs task.",
    )
    p.add_argument("--algo", required=True, choices=list(ALGOS))
    p.add_argument("--env", default="nh_envs/Tracking-v0", help="a registered nh_envs id")
    p.add_argument(
        "--env-kwargs", default="{}", help="JSON object of env kwargs (over the config's)"
    )
    p.add_argument(
        "--config", default=None, help="YAML config (default: agents/configs/<algo>_<task>.yaml)"
    )
    p.add_argument("--timesteps", type=int, default=None, help="env steps (default: the config's)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument(
        "--out", default=None, help="output directory (default: runs/<algo>_<task>_s<seed>)"
    )
    p.add_argument(
        "--name", default=None, help="agent name in the card (default: the out dir name)"
    )
    p.add_argument("--n-envs", type=int, default=None)
    p.add_argument("--eval-freq", type=int, default=None, help="env steps between evaluations")
    p.add_argument("--eval-episodes", type=int, default=None)
    p.add_argument(
        "--residual",
        default=None,
        metavar="BASELINE",
        help="train a residual agent correcting this baseline",
    )
    p.add_argument("--residual-scale", type=float, default=None)
    p.add_argument("--checkpoint-freq", type=int, default=None, help="env steps (0: none)")
    p.add_argument("--checkpoint-dir", default=None)
    p.add_argument(
        "--tensorboard",
        nargs="?",
        const=True,
        default=False,
        metavar="DIR",
        help="log to TensorBoard in DIR (default: <out>/tb); needs the tensorboard package",
    )
    p.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    return p


def parse_train_args(argv: Sequence[str]) -> TrainArgs:
    """``argv`` -> :class:`agents.config.TrainArgs` (errors exit through argparse)."""
    from .config import TrainArgs, task_of

    p = build_parser()
    ns = p.parse_args(list(argv))
    try:
        env_kwargs = json.loads(ns.env_kwargs)
    except json.JSONDecodeError as exc:
        p.error(f"--env-kwargs is not valid JSON ({exc}): {ns.env_kwargs!r}")
    if not isinstance(env_kwargs, dict):
        p.error(f"--env-kwargs must be a JSON object, got {ns.env_kwargs!r}")
    out = ns.out
    if out is None:
        out = f"runs/{ns.algo}_{task_of(ns.env)}_s{ns.seed}"
    return TrainArgs(
        algo=ns.algo,
        env=ns.env,
        env_kwargs=env_kwargs,
        config=ns.config,
        timesteps=ns.timesteps,
        seed=ns.seed,
        out=out,
        n_envs=ns.n_envs,
        eval_freq=ns.eval_freq,
        eval_episodes=ns.eval_episodes,
        residual=ns.residual,
        residual_scale=ns.residual_scale,
        checkpoint_freq=ns.checkpoint_freq,
        checkpoint_dir=ns.checkpoint_dir,
        tensorboard=ns.tensorboard,
        progress_bar=not ns.no_progress,
        name=ns.name,
        argv=tuple(argv),
    )


def main_train(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``nh-envs train``; returns the exit code."""
    argv = list(sys.argv[1:] if argv is None else argv)
    args = parse_train_args(argv)
    from .training import train

    out = train(args)
    print(f"wrote {out}/ (model.zip, card.json, learning_curve.png)")
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main_train())
