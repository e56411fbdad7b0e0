"""The arguments several ``nh-envs`` commands take, declared once."""

from __future__ import annotations

import argparse

from ...evaluation import EVAL_SEED_BASE

__all__ = [
    "positive_int",
    "add_policy_env",
    "add_seed",
    "add_n_jobs",
    "add_json",
    "add_trust_pickle",
]


def positive_int(text: str) -> int:
    """argparse type: an integer >= 1."""
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {text!r}") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {v}")
    return v


def add_policy_env(p: argparse.ArgumentParser) -> None:
    """``--policy``, ``--env`` and ``--env-kwargs``."""
    p.add_argument("--policy", required=True, help="installed policy name (nh-envs list) or a path")
    p.add_argument("--env", required=True, help="env id, e.g. nh_envs/Tracking-v0")
    p.add_argument("--env-kwargs", default=None, help="JSON object (or a .json file) of env kwargs")


def add_seed(p: argparse.ArgumentParser, what: str) -> None:
    """``--seed``, by default the first evaluation seed."""
    p.add_argument(
        "--seed", type=int, default=EVAL_SEED_BASE, help=f"{what} (default {EVAL_SEED_BASE})"
    )


def add_n_jobs(p: argparse.ArgumentParser, default: int, help: str) -> None:
    p.add_argument("--n-jobs", type=positive_int, default=default, help=help)


def add_json(p: argparse.ArgumentParser, help: str) -> None:
    p.add_argument("--json", action="store_true", help=help)


def add_trust_pickle(p: argparse.ArgumentParser) -> None:
    """``--trust-pickle``: allow a pickle-based agent (it can run any code)."""
    p.add_argument(
        "--trust-pickle",
        action="store_true",
        help="also load a pickle-based agent (SB3's model.zip, vecnormalize.pkl): unpickling "
        "runs any code the file holds (ARBITRARY CODE EXECUTION), so only for files you trust; "
        "nh-envs export converts one to the safe format once",
    )
