"""``nh-envs train``: the command line of :func:`agents.training.train`.

    nh-envs train --algo ppo|sac|td3 --env ID [--env-kwargs JSON] [--config YAML]
                  [--timesteps N] [--seed S] [--out DIR] [--overwrite] [--n-envs N]
                  [--eval-freq N] [--eval-episodes N] [--residual BASELINE]
                  [--residual-scale X] [--checkpoint-freq N] [--checkpoint-dir DIR]
                  [--tensorboard [DIR]] [--no-progress]

``python -m agents.training.cli ...`` runs the same thing. The command line is recorded in the card.
Before anything is built, the config is read and checked and ``--out`` is checked
(:func:`agents.training.config.check_out_dir`: a non-empty directory needs ``--overwrite``, which
replaces the run's own files only). A usage error ends in one ``error: ...`` line (exit 2);
the other errors are raised, for ``nh-envs train`` to print as one line.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, NoReturn

from nh_envs.validation import integer, real, value_from

from ..wrappers.residual import MAX_SCALE
from .algorithms import ALGOS

if TYPE_CHECKING:
    from .config import TrainArgs

__all__ = ["main_train", "build_parser", "parse_train_args"]


class _Parser(argparse.ArgumentParser):
    """A usage error ends in one ``error: ...`` line, after the usage (as in ``nh-envs``)."""

    def error(self, message: str) -> NoReturn:
        self.print_usage(sys.stderr)
        self.exit(2, f"error: {message} (see {self.prog} --help)\n")


def _int(lo: int) -> Callable[[str], int]:
    """argparse type: an integer >= ``lo``."""

    def parse(text: str) -> int:
        try:
            return integer("value", int(text), lo=lo)
        except ValueError:  # not an integer, or below lo
            raise argparse.ArgumentTypeError(f"expected an integer >= {lo}, got {text!r}") from None

    return parse


def _scale(text: str) -> float:
    """argparse type of ``--residual-scale``: a number in [0, MAX_SCALE]."""
    try:
        return real("value", float(text), lo=0.0, hi=MAX_SCALE)
    except ValueError:  # not a number, not finite or out of range
        raise argparse.ArgumentTypeError(
            f"expected a number in [0, {MAX_SCALE:g}] (a fraction of the torque limit), "
            f"got {text!r}"
        ) from None


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(
        prog="nh-envs train",
        description="Train a stable-baselines3 agent (PPO, SAC, TD3) on an nh-envs task.",
        epilog="A failure prints one 'error: ...' line; exit status 2 for invalid input, 1 if "
        "the run could not finish, 130 if interrupted (nh-envs --help).",
    )
    p.add_argument("--algo", required=True, choices=list(ALGOS))
    p.add_argument("--env", default="nh_envs/Tracking-v0", help="a registered nh_envs id")
    p.add_argument(
        "--env-kwargs", default="{}", help="JSON object of env kwargs (over the config's)"
    )
    p.add_argument(
        "--config", default=None, help="YAML config (default: agents/configs/<algo>_<task>.yaml)"
    )
    p.add_argument(
        "--timesteps", type=_int(1), default=None, help="env steps (default: the config's)"
    )
    p.add_argument("--seed", type=_int(0), default=0)
    p.add_argument(
        "--out", default=None, help="output directory (default: runs/<algo>_<task>_s<seed>)"
    )
    p.add_argument(
        "--overwrite",
        action="store_true",
        help="train into a non-empty --out: replace the files a run writes there "
        "(model.safetensors, card.json, ...), keep every other file (without it a non-empty --out is refused)",
    )
    p.add_argument(
        "--name", default=None, help="agent name in the card (default: the out dir name)"
    )
    p.add_argument("--n-envs", type=_int(1), default=None)
    p.add_argument("--eval-freq", type=_int(0), default=None, help="env steps between evaluations")
    p.add_argument("--eval-episodes", type=_int(1), default=None)
    p.add_argument(
        "--residual",
        default=None,
        metavar="BASELINE",
        help="train a residual agent correcting this baseline",
    )
    p.add_argument("--residual-scale", type=_scale, default=None)
    p.add_argument("--checkpoint-freq", type=_int(0), default=None, help="env steps (0: none)")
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
    """``argv`` -> :class:`agents.training.config.TrainArgs` (errors exit through argparse)."""
    return _parse(argv)[0]


def _parse(argv: Sequence[str]) -> tuple[TrainArgs, argparse.Namespace]:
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
        try:
            out = f"runs/{ns.algo}_{task_of(ns.env)}_s{ns.seed}"
        except ValueError as exc:
            p.error(f"argument --env: {exc}")
    args = value_from(
        TrainArgs,
        ns,
        env_kwargs=env_kwargs,
        out=out,
        progress_bar=not ns.no_progress,
        argv=tuple(argv),
    )
    return args, ns


def main_train(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``nh-envs train``; returns the exit code. The config and ``--out`` are
    checked before torch is imported (module docstring)."""
    from .config import check_out_dir, resolve_run, train_outputs

    argv = list(sys.argv[1:] if argv is None else argv)
    args, ns = _parse(argv)
    cfg, _, _ = resolve_run(args)  # a bad config fails now, not after the imports
    check_out_dir(args.out, train_outputs(args, cfg), overwrite=ns.overwrite)
    from .trainer import train

    out = train(args)
    print(f"wrote {out}/ (card.json, model.safetensors, learning_curve.png)")
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main_train())
