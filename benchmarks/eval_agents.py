"""Evaluate agents and baselines on the tracking rows of the default suite (its ``paper`` rows
and the ``nh_envs/Tracking`` ones), per scenario: ``rmse_pos_ss`` [mm] and ``torque_rate``.

    python benchmarks/eval_agents.py POLICY [POLICY ...] [--seeds N] [--groups g1,g2] [--json OUT]

A POLICY is a baseline name, a shipped agent name or an agent directory. Seeds are the suite's
evaluation seeds (first N of them). Runs one process (CPU is shared).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from typing import Any

import numpy as np


def rows(groups: set[str] | None) -> list[Any]:
    from nh_envs.bench.suites import get_suite

    out = []
    for sc in get_suite("default"):
        if not sc.env_id.startswith("nh_envs/Tracking") and sc.group not in ("paper",):
            continue
        if groups and sc.group not in groups:
            continue
        out.append(sc)
    return out


def resolve(name: str) -> Any:
    import os

    import agents

    if os.path.isdir(name) or name in agents.shipped():
        pol = agents.load(name)
        return pol
    return name


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser()
    p.add_argument("policies", nargs="+")
    p.add_argument("--seeds", type=int, default=3)
    p.add_argument("--groups", default="")
    p.add_argument("--only", default="", help="comma list of scenario names")
    p.add_argument("--json", default=None)
    a = p.parse_args(argv)
    import torch

    torch.set_num_threads(1)
    from nh_envs.evaluation import evaluate

    groups = set(a.groups.split(",")) if a.groups else None
    only = set(a.only.split(",")) if a.only else None
    result: dict[str, dict[str, dict[str, float]]] = {}
    for sc in rows(groups):
        if only and sc.name not in only:
            continue
        for name in a.policies:
            pol = resolve(name)
            seeds = sc.seeds[: a.seeds]
            res = evaluate(
                pol,
                sc.env_id,
                dict(sc.env_kwargs),
                episodes=len(seeds),
                seed=seeds[0],
                keep_series=False,
                scenario=sc.name,
                errors="record",
            )
            ms = res.metrics()
            row = {
                k: float(np.mean([m[k] for m in ms])) if ms else math.nan
                for k in ("rmse_pos_ss", "torque_rate", "failed")
            }
            row["group"] = sc.group
            result.setdefault(sc.name, {})[name] = row
            print(
                f"{sc.name:28s} {sc.group:11s} {name:40s} rmse_ss {1e3 * row['rmse_pos_ss']:9.3f} mm"
                f"  rate {row['torque_rate']:.3f} failed {row['failed']:.2f}",
                flush=True,
            )
    if a.json:
        with open(a.json, "w") as fh:
            json.dump(result, fh, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
