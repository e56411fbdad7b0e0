"""``nh-envs bench``: a suite x policies -> leaderboard.csv, leaderboard.md, run.json, plots."""

from __future__ import annotations

import argparse
import importlib.util
import os
import shlex
import sys
from collections.abc import Sequence
from typing import Any

from .arguments import add_n_jobs, add_overwrite
from .common import CLIError, load_policies, progress_bar
from .errors import EXIT_FAILURE
from .outdir import check_out_dir

HELP = "run a suite and write the leaderboard"
DESCRIPTION = (
    "Evaluate policies on a scenario suite and write "
    "leaderboard.csv, leaderboard.md, run.json and PNG plots."
)


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--suite", default="default", help="suite name or .yaml/.json file")
    p.add_argument(
        "--policies",
        default="all",
        help="'all' (baselines + shipped agents), 'baselines', 'agents' or a "
        "comma-separated list of names/paths",
    )
    p.add_argument("--out", default="results", help="output folder (default results/)")
    add_overwrite(p)
    add_n_jobs(p, default=max(1, os.cpu_count() or 1), help="processes (default: every core)")
    p.add_argument("--scenarios", default=None, help="comma-separated subset of the suite")
    p.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    p.add_argument(
        "--backend",
        choices=("local", "ray"),
        default="local",
        help="local processes (default) or Ray tasks (needs nh-envs[ray])",
    )
    p.add_argument(
        "--address",
        default=None,
        help="--backend ray: join this cluster ('auto', 'ray://HOST:10001' or HOST:PORT); "
        "default: start a local one of --n-jobs CPUs",
    )
    p.add_argument(
        "--resume",
        action="store_true",
        help="skip the episodes already in OUT/episodes.jsonl (a previous, interrupted run)",
    )


def select_policies(text: str) -> tuple[list[Any], list[str]]:
    """``--policies``: ``all``, a group (``baselines``, ``agents``, a third-party package's) or
    a comma-separated list of names and paths; and the notes on skipped groups."""
    from ..policies import all_policies, provider, resolve_policies

    notes: list[str] = []
    group = provider(text) if text != "all" else None
    if text == "all":
        specs, notes = all_policies()
    elif group is not None:
        ok, note = group.status()
        if not ok:
            raise CLIError(f"--policies {text}: {note}")
        specs = [group.get(n) for n in group.names()]
    else:
        names = [t.strip() for t in text.split(",") if t.strip()]
        if not names:
            raise CLIError("--policies is empty; give 'all', 'baselines', 'agents' or names")
        specs = resolve_policies(names)
    if not specs:
        raise CLIError(f"--policies {text!r} selects no policy (see nh-envs list)")
    return specs, notes


def load_suite(suite: str) -> list[Any]:
    """``--suite``: a name or a file; a file that does not parse names the file."""
    from ...readers import DataFileError
    from ..suites import get_suite

    try:
        return get_suite(suite)
    except DataFileError as exc:
        raise CLIError(f"--suite: {exc}") from None


def check_plots(plots: bool) -> None:
    """The plots need matplotlib: fail before the run, not after it."""
    if plots and importlib.util.find_spec("matplotlib") is None:
        raise CLIError(
            "the plots need matplotlib: pip install 'nh-envs[plots]' (or pass --no-plots)",
            status=EXIT_FAILURE,
        )


def run(args: argparse.Namespace, argv: Sequence[str]) -> int:
    from ..backends import make_backend
    from ..leaderboard import run_bench
    from ..report import result_files, write_results
    from ..results_store import FILENAME, ResultsStore
    from ..suites import validate_suite

    scenarios = load_suite(args.suite)
    if args.scenarios:
        want = [s.strip() for s in args.scenarios.split(",") if s.strip()]
        if not want:
            raise CLIError(f"--scenarios {args.scenarios!r} names no scenario")
        names = {s.name for s in scenarios}
        unknown = [w for w in want if w not in names]
        if unknown:
            raise CLIError(
                f"--scenarios: unknown scenario(s) {unknown} in suite "
                f"{args.suite!r}; choose from {sorted(names)}"
            )
        scenarios = [s for s in scenarios if s.name in want]
    specs, notes = load_policies(
        "--policies", args.policies, lambda: select_policies(args.policies)
    )
    validate_suite(scenarios, check_envs=True)  # a bad kwarg fails now, naming the scenario
    check_plots(not args.no_plots)
    files = [*result_files([sc.name for sc in scenarios], plots=not args.no_plots), FILENAME]
    # before the run, not after it; --resume continues the command's own files in --out
    check_out_dir(args.out, files, overwrite=args.overwrite or args.resume)
    for n in notes:
        print(f"note: {n}", file=sys.stderr)
    n_jobs = args.n_jobs
    from ..seeds import expand

    runs = len(expand(specs)) + 1  # every training seed, and the zero-torque reference
    n_eps = sum(len(sc.seeds) for sc in scenarios) * runs
    print(
        f"bench: suite {args.suite!r}: {len(scenarios)} scenarios x {len(specs)} policies "
        f"({', '.join(s.name for s in specs)}; {runs - 1} with every training seed, and the "
        f"zero-torque reference), {n_eps} episodes on {n_jobs} process(es)",
        file=sys.stderr,
    )
    bar = progress_bar(n_eps, "episodes", "ep")
    try:
        with (
            ResultsStore.in_dir(args.out, resume=args.resume) as store,
            make_backend(args.backend, n_jobs=n_jobs, address=args.address) as backend,
        ):
            res = run_bench(
                args.suite,
                scenarios,
                specs,
                n_jobs=n_jobs,
                progress=bar.update,
                notes=notes,
                backend=backend,
                store=store,
                rerun_series=not args.no_plots,
            )
    except KeyboardInterrupt:
        bar.close()
        print(
            f"interrupted: the finished episodes are in {os.path.join(args.out, FILENAME)}; "
            "rerun with --resume",
            file=sys.stderr,
        )
        return 130
    finally:
        bar.close()
    plotted = {e.scenario for e in res.episodes if e.series is not None and e.applicable}
    pbar = progress_bar(len(plotted) if not args.no_plots else 0, "plots", "scenario")
    try:
        paths = write_results(
            res,
            args.out,
            command=shlex.join(["nh-envs", *argv]),
            argv=list(sys.argv),
            n_jobs=n_jobs,
            plots=not args.no_plots,
            progress=pbar.update,
        )
    finally:
        pbar.close()
    print(
        f"wrote {paths['csv']}, {paths['md']}, {paths['run']} and {len(paths['plots'])} "
        f"plots in {res.wall_time_s:.0f} s of evaluation",
        file=sys.stderr,
    )
    if res.errors:
        print(
            f"error: {len(res.errors)} episode(s) raised; first: {res.errors[0].scenario} / "
            f"{res.errors[0].policy}: {res.errors[0].reason} (all in {paths['run']})",
            file=sys.stderr,
        )
        return 1
    return 0
