"""What ``make bench`` costs: the episodes of a suite × every policy × every training seed, and
their CPU time, measured one episode per (scenario, policy) and multiplied out.

    python benchmarks/bench_budget.py --suite test --training-seeds 5 [--policies all]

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
    a = ap.parse_args(argv)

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


if __name__ == "__main__":
    sys.exit(main())
