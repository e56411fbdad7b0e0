"""What ``make bench`` costs: the episodes of a suite × every policy × every training seed, and
their CPU time, measured one episode per (scenario, policy) and multiplied out.

    python benchmarks/bench_budget.py --suite test --training-seeds 5 [--policies all]
    python benchmarks/bench_budget.py --suite test --project docs/results   # no episodes run

``--project DIR`` runs nothing: it scales the wall time of a committed full run (``DIR``'s
``run.json`` and ``leaderboard.csv``, e.g. the dev snapshot) to ``--suite``, with a cost per
episode of ``steps × (E + step_cost_us)`` (``step_cost_us``: each policy's own compute per step
in that run; ``E``: the simulator's cost per step, solved so the model reproduces the run's
wall time × its processes), and prints the estimate for E = that value. Use it when the machine
is too loaded for ``process_time`` to mean anything.

Each (scenario, policy) runs one episode (its first evaluation seed, the shipped agent) in this
process; its CPU time (``time.process_time``: this process only, so a loaded machine inflates
it less than the wall clock) times the scenario's seeds times the policy's training seeds
(``--training-seeds`` for the learned policies, or the count each ships when it ships more) is
its share. The estimate of the wall time on ``--cores`` cores divides the total by the cores
(the bench keeps them busy: one episode per process). It prints the table and the total; it
asserts nothing (docs/benchmarks.md: compute figures are printed, never asserted).
"""

from __future__ import annotations

import argparse
import sys
import time
from collections import defaultdict


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--suite", default="test")
    ap.add_argument("--policies", default="all")
    ap.add_argument("--training-seeds", type=int, default=5)
    ap.add_argument("--cores", type=int, default=2)
    ap.add_argument("--scenarios", default=None, help="comma-separated subset")
    ap.add_argument("--project", default=None, help="scale this full run's wall time instead")
    a = ap.parse_args(argv)
    if a.project:
        return project(a)

    import nh_envs  # noqa: F401
    from nh_envs.bench.cli.cmd_bench import select_policies
    from nh_envs.bench.protocol import is_learned
    from nh_envs.bench.reference import ZeroTorque
    from nh_envs.bench.seeds import expand
    from nh_envs.bench.suites import get_suite
    from nh_envs.evaluation import Job
    from nh_envs.evaluation.jobs import run_jobs

    scenarios = get_suite(a.suite)
    if a.scenarios:
        want = set(a.scenarios.split(","))
        scenarios = [s for s in scenarios if s.name in want]
    specs, _ = select_policies(a.policies)
    specs = [*specs, ZeroTorque()]
    total = 0.0
    per_policy: dict[str, float] = defaultdict(float)
    episodes = 0
    for sc in scenarios:
        kw = tuple(sorted(dict(sc.env_kwargs).items()))
        for spec in specs:
            t0 = time.process_time()
            (res,) = run_jobs([Job(sc.name, spec, sc.env_id, kw, sc.seeds[0], False)], 1)
            cpu = time.process_time() - t0
            if not res.applicable:
                continue
            seeds = len(expand([spec])) if hasattr(spec, "seed_factories") else 1
            if is_learned(spec):
                seeds = max(seeds, a.training_seeds)
            n = len(sc.seeds) * seeds
            episodes += n
            per_policy[spec.name] += n * cpu
            total += n * cpu
        print(f"{sc.name:32s} done ({total / 60:.1f} CPU-min so far)", file=sys.stderr)
    print(f"\n{'policy':28s} CPU-min")
    for p, c in sorted(per_policy.items(), key=lambda kv: -kv[1]):
        print(f"{p:28s} {c / 60:7.2f}")
    print(
        f"\nsuite {a.suite!r}: {len(scenarios)} scenarios, {episodes} applicable episodes "
        f"({a.training_seeds} training seeds per learned policy): {total / 60:.1f} CPU-min, "
        f"≈ {total / 60 / a.cores:.1f} min on {a.cores} cores"
    )
    return 0


def _steps(sc: object) -> int:
    import gymnasium as gym

    env = gym.make(sc.env_id, disable_env_checker=True, **dict(sc.env_kwargs))  # type: ignore[attr-defined]
    cfg = env.unwrapped.config
    env.close()
    return int(round(cfg.duration / cfg.dt))


def project(a: argparse.Namespace) -> int:
    """``--project`` (module docstring)."""
    import csv
    import json
    from pathlib import Path

    import nh_envs  # noqa: F401
    from nh_envs.bench.suites import get_suite

    folder = Path(a.project)
    run = json.loads((folder / "run.json").read_text())
    rows = [r for r in csv.DictReader(open(folder / "leaderboard.csv")) if r["status"] == "ok"]
    kinds = {p["name"]: p.get("kind", "") for p in run["policies"]}
    dev = {sc["name"]: sc for sc in run["scenarios"]}
    from nh_envs.bench.suites import Scenario

    dev_sc = {n: Scenario(**{**d, "seeds": tuple(d["seeds"])}) for n, d in dev.items()}
    cost = {}  # policy -> mean step cost [µs]
    ran: dict[str, set[str]] = defaultdict(set)  # policy -> dev scenarios it ran
    acc: dict[str, list[float]] = defaultdict(list)
    for r in rows:
        acc[r["policy"]].append(float(r["step_cost_us_mean"]))
        ran[r["policy"]].add(r["scenario"])
    cost = {p: sum(v) / len(v) for p, v in acc.items()}
    steps_dev = {n: _steps(sc) for n, sc in dev_sc.items()}
    # the dev run: every (scenario, policy) that ran, its seeds, one training seed
    work_dev = [(steps_dev[r["scenario"]] * int(r["episodes"]), cost[r["policy"]]) for r in rows]
    cpu = float(run["wall_time_s"]) * int(run["n_jobs"])
    n_steps = sum(n for n, _ in work_dev)
    e_env = (cpu * 1e6 - sum(n * c for n, c in work_dev)) / n_steps  # [µs per step]
    # the target suite: the dev row each test row mirrors (same group order, same families)
    test = get_suite(a.suite)
    twins = {}
    dev_by_group: dict[str, list[str]] = defaultdict(list)
    for n, sc in dev_sc.items():
        dev_by_group[sc.group].append(n)
    test_by_group: dict[str, list[object]] = defaultdict(list)
    for sc in test:
        test_by_group[sc.group].append(sc)
    for g, scs in test_by_group.items():
        for i, sc in enumerate(scs):
            twins[sc.name] = dev_by_group[g][i]  # type: ignore[attr-defined]
    total = 0.0
    episodes = 0
    for sc in test:
        twin = twins[sc.name]
        st = _steps(sc)
        for p in ran:
            if twin not in ran[p]:
                continue
            seeds = a.training_seeds if kinds.get(p) == "agent" else 1
            n = len(sc.seeds) * seeds
            episodes += n
            total += n * st * (e_env + cost[p]) * 1e-6
    # the zero-torque reference: the simulator only
    total += sum(len(sc.seeds) * _steps(sc) * e_env * 1e-6 for sc in test)
    print(
        f"from {folder}: {run['episodes']} episodes in {run['wall_time_s']} s on "
        f"{run['n_jobs']} processes -> simulator {e_env:.0f} µs/step beside each policy's own "
        f"step cost\nsuite {a.suite!r}: {episodes} episodes ({a.training_seeds} training seeds "
        f"per learned policy) + the zero-torque reference: {total / 60:.1f} CPU-min, "
        f"≈ {total / 60 / a.cores:.1f} min on {a.cores} cores"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
