"""``nh-envs compare RUN SNAPSHOT``: two bench outputs cell by cell (:mod:`nh_envs.bench.compare`).

Exit 0 when every cell is within its tolerance and no episode's status differs, 1 when not
(the cells and episodes are listed), 2 when the two cannot be compared (one ``error:`` line).
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence

from .arguments import nonneg_float
from .common import CLIError
from .errors import EXIT_FAILURE, EXIT_OK
from .table import fmt, table

HELP = "compare two bench outputs cell by cell, within per-metric tolerances"
DESCRIPTION = (
    "Compare the leaderboard.csv of two nh-envs bench output directories (RUN against "
    "SNAPSHOT) cell by cell, step_cost_us and reason aside, and the status of their episodes "
    "(episodes.jsonl). Counts, ranks and success/failure are compared exactly; the continuous "
    "metrics within |run - snapshot| <= atol + rtol |snapshot| (default rtol 1e-3, the "
    "leaderboard's 3 significant digits; atol a per-metric floor: 1e-9 in SI units, 1e-3 for saturation). Exit 0 within tolerance, 1 "
    "not. See docs/reproducibility.md."
)
#: at most this many cells are listed per (policy, scenario)
_MOST = 12


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("run", help="a bench output directory (nh-envs bench --out RUN)")
    p.add_argument("snapshot", help="the directory to compare it with (e.g. docs/results)")
    p.add_argument(
        "--rtol",
        type=nonneg_float,
        default=None,
        help="relative tolerance of every continuous metric (default 1e-3)",
    )
    p.add_argument(
        "--atol",
        type=nonneg_float,
        default=None,
        help="absolute tolerance of every continuous metric (default: its own floor)",
    )


def run(args: argparse.Namespace, argv: Sequence[str]) -> int:
    from ..compare import CompareError, compare_dirs

    try:
        res = compare_dirs(args.run, args.snapshot, rtol=args.rtol, atol=args.atol)
    except CompareError as exc:
        raise CLIError(str(exc)) from None
    for note in res.notes:
        print(f"note: {note}")
    if res.beyond:
        groups: dict[tuple[str, str], list] = {}
        for c in res.beyond:
            groups.setdefault((c.policy, c.scenario), []).append(c)
        print(f"{len(res.beyond)} of {res.cells} cells beyond tolerance, in {len(groups)} rows:")
        for (policy, scenario), cells in groups.items():
            print(f"\n{policy} / {scenario}")
            body = [
                [c.column, c.run or "-", c.snapshot or "-", _rel(c.rel), c.tol.describe()]
                for c in cells[:_MOST]
            ]
            print(table(["column", "run", "snapshot", "rel diff", "tolerance"], body))
            if len(cells) > _MOST:
                print(f"... and {len(cells) - _MOST} more")
    if res.flips:
        print(f"\n{len(res.flips)} episode(s) whose status differs:")
        body = [[f.policy, f.scenario, str(f.seed), f.run, f.snapshot, f.reason] for f in res.flips]
        print(table(["policy", "scenario", "seed", "run", "snapshot", "reason"], body))
    print(
        f"{'within tolerance' if res.ok else 'summary'}: {res.cells} cells of {res.rows} rows "
        f"({args.run} against {args.snapshot}): {res.identical} bit for bit, "
        f"{res.cells - res.identical - len(res.beyond)} within tolerance, {len(res.beyond)} beyond"
    )
    if res.ok:
        return EXIT_OK
    return EXIT_FAILURE


def _rel(x: float) -> str:
    return "-" if x != x else ("inf" if x == float("inf") else fmt(x))
