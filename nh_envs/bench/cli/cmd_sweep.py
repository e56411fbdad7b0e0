"""``nh-envs sweep``: a hyperparameter sweep with Ray Tune, by the installed policy package that
has one (the agents package's ``agents.training.sweep``, through its entry point; it needs
``pip install 'nh-envs[rl,ray]'``)."""

from __future__ import annotations

import argparse
import os
from collections.abc import Sequence

from .arguments import add_n_jobs
from .common import CLIError

HELP = "sweep training hyperparameters with Ray Tune (needs nh-envs[rl,ray])"
DESCRIPTION = (
    "Train every variant x seed of a sweep file (agents/configs/sweeps/*.yaml) as Ray Tune "
    "trials, with optional ASHA early stopping; write results.csv, results.md and best/ (the "
    "best trial's agent directory) into --out. --resume continues an interrupted sweep."
)


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("config", help="sweep file (YAML), or the name of one in agents/configs/sweeps")
    p.add_argument("--out", default=None, help="output folder (default runs/sweeps/<name>)")
    add_n_jobs(
        p,
        default=max(1, os.cpu_count() or 1),
        help="CPUs of the local Ray cluster (default: every core; not with --address)",
    )
    p.add_argument(
        "--address",
        default=None,
        help="join this Ray cluster ('auto', 'ray://HOST:10001' or HOST:PORT); "
        "default: start a local one",
    )
    p.add_argument(
        "--resume", action="store_true", help="continue the sweep in --out (Tune's restore)"
    )


def run(args: argparse.Namespace, argv: Sequence[str]) -> int:
    from ..backends import ray_session
    from ..policies import find_hook

    if args.address and args.address.startswith("ray://"):
        raise CLIError(
            "--address ray://...: the sweep runs on a node of the cluster (through the Ray "
            "client its files would be written on the head node); use --address auto there"
        )

    _, sweep, notes = find_hook("sweep")
    if sweep is None:
        why = "; ".join(notes) or "no installed policy package declares sweep"
        raise CLIError(f"nh-envs sweep: the agents package is not available ({why})")
    with ray_session(args.address, None if args.address else args.n_jobs, what="nh-envs sweep"):
        return int(sweep(args.config, out=args.out, resume=args.resume) or 0)
