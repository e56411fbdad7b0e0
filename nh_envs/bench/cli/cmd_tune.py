"""``nh-envs tune``: tune a baseline's gains on the suite's tuning seeds (:mod:`..tune`)."""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Sequence

from ...validation import value_from
from .arguments import add_overwrite, nonneg_int, positive_float, positive_int
from .common import CLIError

HELP = "tune a baseline's gains with Optuna TPE on the tuning seeds (needs nh-envs[tune])"
DESCRIPTION = (
    "Search a tracking law's gains (Optuna's TPE, seeded) within its search space, on the "
    "suite's tracking scenarios and the tuning seeds 0, 1, ... (below the evaluation seeds). "
    "The objective is the mean log10(rmse_pos_ss), a failed episode penalised, with a penalty "
    "where torque_rate exceeds 3 x the paper gains'. Trial 0 is the paper gains. Writes "
    "<policy>.json (the gains file: nh-envs eval --policy DIR/<policy>.json runs it as "
    "<policy>_tuned) and <policy>.card.json (budget, CPU time, seeds, history) into --out."
)


def _range(text: str) -> tuple[str, float, float]:
    """``NAME=LO:HI`` (argparse type)."""
    name, sep, rest = text.partition("=")
    lo_s, sep2, hi_s = rest.partition(":")
    try:
        if not (sep and sep2 and name):
            raise ValueError
        lo, hi = float(lo_s), float(hi_s)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected NAME=LO:HI (e.g. k1=2:50), got {text!r}"
        ) from None
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise argparse.ArgumentTypeError(f"expected finite ends, got {text!r}")
    return name, lo, hi


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--policy", required=True, help="the law to tune (a baseline name)")
    p.add_argument(
        "--suite", default="dev", help="suite (default dev: the default suite until a split)"
    )
    p.add_argument(
        "--budget-cpu-min",
        type=positive_float,
        required=True,
        help="CPU minutes of the search (episodes run serially in this process)",
    )
    p.add_argument("--seed", type=nonneg_int, default=0, help="the sampler's seed (default 0)")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--trials", type=positive_int, default=None, help="at most this many trials")
    p.add_argument(
        "--tuning-seeds",
        type=positive_int,
        default=1,
        help="tuning seeds per scenario, 0 .. N-1 (default 1)",
    )
    p.add_argument(
        "--max-duration",
        type=positive_float,
        default=None,
        help="cap each episode at this many seconds (default: the scenario's duration)",
    )
    p.add_argument(
        "--scenarios", default=None, help="comma-separated scenario names (default: every row)"
    )
    p.add_argument(
        "--range",
        type=_range,
        action="append",
        default=[],
        metavar="NAME=LO:HI",
        help="narrow a gain's search range (within the validated one); repeatable",
    )
    add_overwrite(p)


def run(args: argparse.Namespace, argv: Sequence[str]) -> int:
    from ..tune import TuneConfig, tune

    ranges: dict[str, tuple[float, float]] = {}
    for name, lo, hi in args.range:
        if name in ranges:
            raise CLIError(f"--range {name} is given twice")
        ranges[name] = (lo, hi)
    scenarios = tuple(s for s in (args.scenarios or "").split(",") if s)
    cfg = value_from(
        TuneConfig, args, n_seeds=args.tuning_seeds, scenarios=scenarios, ranges=ranges
    )
    tune(cfg, args.out, overwrite=args.overwrite, progress=lambda s: print(s, file=sys.stderr))
    return 0
