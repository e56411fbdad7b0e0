"""The arguments several ``nh-envs`` commands take, declared once, and the parser class."""

from __future__ import annotations

import argparse
import math
import sys
from typing import NoReturn

from ...evaluation import EVAL_SEED_BASE
from .errors import EXIT_USAGE

__all__ = [
    "ArgumentParser",
    "positive_int",
    "nonneg_int",
    "positive_float",
    "nonneg_float",
    "add_policy_env",
    "add_seed",
    "add_n_jobs",
    "add_json",
    "add_overwrite",
    "add_trust_pickle",
]


class ArgumentParser(argparse.ArgumentParser):
    """argparse's parser whose usage error ends in one ``error: ...`` line (as every other
    ``nh-envs`` error does), after the usage; exit status 2."""

    def error(self, message: str) -> NoReturn:
        self.print_usage(sys.stderr)
        self.exit(EXIT_USAGE, f"error: {message} (see {self.prog} --help)\n")


def _int_at_least(lo: int, text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= {lo}, got {text!r}") from None
    if v < lo:
        raise argparse.ArgumentTypeError(f"expected an integer >= {lo}, got {v}")
    return v


def positive_int(text: str) -> int:
    """argparse type: an integer >= 1."""
    return _int_at_least(1, text)


def nonneg_int(text: str) -> int:
    """argparse type: an integer >= 0 (a seed)."""
    return _int_at_least(0, text)


def positive_float(text: str) -> float:
    """argparse type: a finite number > 0."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {text!r}") from None
    if not (math.isfinite(v) and v > 0):
        raise argparse.ArgumentTypeError(f"expected a finite number > 0, got {text!r}")
    return v


def nonneg_float(text: str) -> float:
    """argparse type: a finite number >= 0 (a tolerance)."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number >= 0, got {text!r}") from None
    if not (math.isfinite(v) and v >= 0):
        raise argparse.ArgumentTypeError(f"expected a finite number >= 0, got {text!r}")
    return v


def add_policy_env(p: argparse.ArgumentParser) -> None:
    """``--policy``, ``--env`` and ``--env-kwargs``."""
    p.add_argument("--policy", required=True, help="installed policy name (nh-envs list) or a path")
    p.add_argument("--env", required=True, help="env id, e.g. nh_envs/Tracking-v0")
    p.add_argument("--env-kwargs", default=None, help="JSON object (or a .json file) of env kwargs")


def add_seed(p: argparse.ArgumentParser, what: str) -> None:
    """``--seed`` (>= 0), by default the first evaluation seed."""
    p.add_argument(
        "--seed", type=nonneg_int, default=EVAL_SEED_BASE, help=f"{what} (default {EVAL_SEED_BASE})"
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


def add_overwrite(p: argparse.ArgumentParser) -> None:
    """``--overwrite``: write into a non-empty ``--out`` (only the command's own files)."""
    p.add_argument(
        "--overwrite",
        action="store_true",
        help="write into a non-empty --out directory: replace the files this command writes "
        "there, keep every other file (without it a non-empty --out is refused)",
    )
