"""``nh-envs eval``: one policy on one env, a metrics table (or ``--json``)."""

from __future__ import annotations

import argparse
import json
import math
from collections.abc import Sequence

from ...evaluation.metrics import METRICS
from ...validation import choice
from .arguments import (
    add_json,
    add_n_jobs,
    add_policy_env,
    add_seed,
    add_trust_pickle,
    positive_int,
)
from .common import check_display, check_env_id, load_policies, parse_env_kwargs, progress_bar
from .table import fmt, table

HELP = "evaluate one policy on one env"
DESCRIPTION = "Evaluate a policy on an env and print its metrics."


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_policy_env(p)
    add_trust_pickle(p)
    p.add_argument("--episodes", type=positive_int, default=5, help="episodes (default 5)")
    add_seed(p, "first seed")
    add_n_jobs(p, default=1, help="processes (default 1)")
    add_json(p, help="print JSON instead of a table")


def run(args: argparse.Namespace, argv: Sequence[str]) -> int:
    from ...evaluation import evaluate
    from ..policies import resolve_policy

    check_env_id(args.env)
    kw = parse_env_kwargs(args.env_kwargs)
    if kw.get("render_mode") is not None:
        choice("--env-kwargs render_mode", kw["render_mode"], ("human", "rgb_array"))
        if kw["render_mode"] == "human":
            check_display('--env-kwargs {"render_mode": "human"}')
    spec = load_policies(
        "--policy", args.policy, lambda: resolve_policy(args.policy, trust_pickle=args.trust_pickle)
    )
    bar = progress_bar(args.episodes, f"eval {spec.name}", "ep") if not args.json else None
    try:
        res = evaluate(
            spec,
            args.env,
            kw,
            episodes=args.episodes,
            seed=args.seed,
            n_jobs=args.n_jobs,
            keep_series=False,
            progress=bar.update if bar is not None else False,
        )
    finally:
        if bar is not None:
            bar.close()
    if args.json:
        print(
            json.dumps(
                {
                    "policy": res.policy,
                    "env_id": res.env_id,
                    "env_kwargs": kw,
                    "episodes": res.rows(),
                    "summary": {
                        k: dict(zip(("mean", "lo", "hi"), v)) for k, v in res.summary().items()
                    },
                },
                indent=2,
                default=float,
            )
        )
        return 0
    if not res.applicable:
        print(f"{res.policy} on {res.env_id}: not applicable ({res.episodes[0].reason})")
        return 0
    rows = []
    for e in res.episodes:
        rows.append([str(e.seed), e.status, *(fmt(e.metrics.get(k, math.nan)) for k in METRICS)])
    summ = res.summary()
    rows.append(["mean", "", *(fmt(summ[k][0]) for k in METRICS)])
    rows.append(["95% lo", "", *(fmt(summ[k][1]) for k in METRICS)])
    rows.append(["95% hi", "", *(fmt(summ[k][2]) for k in METRICS)])
    print(f"{res.policy} on {res.env_id} {json.dumps(kw) if kw else ''}".rstrip())
    print(table(["seed", "status", *METRICS], rows))
    for e in res.episodes:
        if e.reason:
            print(f"seed {e.seed}: {e.reason}")
    return 0
