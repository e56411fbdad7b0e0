"""The benchmark runner and its leaderboard (``nh-envs bench``): CSV, Markdown, plots, run.json.

:func:`run_bench` evaluates every policy on every scenario of a suite (one episode per seed,
``n_jobs`` processes or Ray tasks, :mod:`nh_envs.bench.backends`; finished episodes are
written to ``episodes.jsonl`` as they finish, :mod:`nh_envs.bench.results_store`),
:func:`aggregate` turns the episodes into one :class:`Entry` per
(scenario, policy): the mean and a 95 % bootstrap interval over the seeds of every metric, and
the policy's rank in the scenario. Ranking (docs/benchmarks.md: ``rmse_pos_ss`` is the headline):
among the policies that can run the scenario, fewer failed episodes first, then the smaller
mean ``rmse_pos_ss``; ties share the average rank. The summary gives each policy's mean rank
over the scenarios it was ranked in (with that count, its wins and its failed episodes).
Policies that cannot run a scenario appear as ``n/a``; a policy that raised appears as
``error`` with its message (and ``nh-envs bench`` exits non-zero).
"""

from __future__ import annotations

import csv
import json
import math
import os
import platform
import subprocess
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

from ..evaluation import EpisodeResult, iter_jobs
from ..evaluation import metrics as _m
from .backends import LocalBackend, execute
from .suites import Scenario

__all__ = [
    "Entry",
    "BenchResult",
    "aggregate",
    "rank_entries",
    "summary",
    "run_bench",
    "write_csv",
    "write_markdown",
    "write_run_json",
    "write_results",
    "result_files",
    "LEADERBOARD_METRICS",
    "sim_to_sim_pairs",
    "sim_to_sim_gap",
]

#: the columns of the Markdown table (all metrics are in the CSV)
LEADERBOARD_METRICS = (_m.HEADLINE, *(m for m in _m.METRICS if m != _m.HEADLINE))
_UNITS = {
    "rmse_pos_ss": "m",
    "rmse_pos": "m",
    "max_pos": "m",
    "rmse_heading": "rad",
    "effort": "N²m²",
    "torque_rate": "N m",
    "peak_slip": "m/s",
    "step_cost_us": "µs",
}


@dataclass
class Entry:
    """One (scenario, policy) cell of the leaderboard."""

    scenario: str
    group: str
    policy: str
    status: str  # "ok" | "n/a" | "error"
    episodes: int = 0
    failed: int = 0
    stats: dict[str, tuple[float, float, float]] = field(default_factory=dict)
    rank: float = math.nan
    reason: str = ""

    @property
    def ranked(self) -> bool:
        return not math.isnan(self.rank)


@dataclass
class BenchResult:
    suite: str
    scenarios: list[Scenario]
    policies: list[Any]  # policy factories (nh_envs.evaluation.policy)
    episodes: list[EpisodeResult]
    entries: list[Entry]
    wall_time_s: float
    notes: list[str] = field(default_factory=list)

    @property
    def errors(self) -> list[EpisodeResult]:
        return [e for e in self.episodes if e.status == "error"]


def aggregate(
    episodes: Sequence[EpisodeResult],
    scenarios: Sequence[Scenario],
    policies: Sequence[str],
    *,
    boot_seed: int = 0,
) -> list[Entry]:
    """One :class:`Entry` per (scenario, policy), in suite then policy order, ranked."""
    by: dict[tuple[str, str], list[EpisodeResult]] = {}
    for ep in episodes:
        by.setdefault((ep.scenario, ep.policy), []).append(ep)
    entries = []
    for sc in scenarios:
        for pol in policies:
            eps = sorted(by.get((sc.name, pol), []), key=lambda e: e.seed)
            errs = [e for e in eps if e.status == "error"]
            runs = [e for e in eps if e.applicable]
            if errs:
                entries.append(
                    Entry(sc.name, sc.group, pol, "error", len(eps), reason=errs[0].reason)
                )
            elif not runs:
                reason = eps[0].reason if eps else "not run"
                entries.append(Entry(sc.name, sc.group, pol, "n/a", reason=reason))
            else:
                stats = {
                    k: _m.bootstrap_ci([e.metrics[k] for e in runs], seed=boot_seed)
                    for k in _m.METRICS
                }
                fails = [e for e in runs if e.status == "failed"]
                entries.append(
                    Entry(
                        sc.name,
                        sc.group,
                        pol,
                        "ok",
                        len(runs),
                        len(fails),
                        stats,
                        reason=fails[0].reason if fails else "",
                    )
                )
    rank_entries(entries)
    return entries


def _rank_key(e: Entry) -> tuple[float, float]:
    v = e.stats[_m.HEADLINE][0]
    return e.failed / max(e.episodes, 1), (v if math.isfinite(v) else math.inf)


def rank_entries(entries: Sequence[Entry]) -> None:
    """Set ``Entry.rank`` per scenario (module docstring); unranked entries keep NaN."""
    scen: dict[str, list[Entry]] = {}
    for e in entries:
        if e.status == "ok":
            scen.setdefault(e.scenario, []).append(e)
    for group in scen.values():
        group.sort(key=_rank_key)
        i = 0
        while i < len(group):
            j = i
            while j + 1 < len(group) and _rank_key(group[j + 1]) == _rank_key(group[i]):
                j += 1
            for k in range(i, j + 1):
                group[k].rank = (i + j) / 2.0 + 1.0
            i = j + 1


def summary(entries: Sequence[Entry], policies: Sequence[str]) -> list[dict[str, Any]]:
    """Per policy: mean rank, scenarios ranked, wins, failed episodes, n/a and error cells;
    sorted by mean rank (unranked policies last)."""
    rows: list[dict[str, Any]] = []
    for pol in policies:
        mine = [e for e in entries if e.policy == pol]
        ranked = [e for e in mine if e.ranked]
        rows.append(
            {
                "policy": pol,
                "mean_rank": (sum(e.rank for e in ranked) / len(ranked)) if ranked else math.nan,
                "scenarios": len(ranked),
                "wins": sum(1 for e in ranked if e.rank == 1.0),
                "failed_episodes": sum(e.failed for e in mine),
                "not_applicable": sum(1 for e in mine if e.status == "n/a"),
                "errors": sum(1 for e in mine if e.status == "error"),
            }
        )
    rows.sort(key=lambda r: (math.isnan(r["mean_rank"]), r["mean_rank"], r["policy"]))
    return rows


# -- sim-to-sim gap (the pymunk plant; issue #7) -------------------------------------------------
def sim_to_sim_pairs(scenarios: Sequence[Scenario]) -> list[tuple[Scenario, Scenario]]:
    """``(rigid row, pymunk row)`` pairs: a ``plant="pymunk"`` row and the row with the same env
    id, seeds and kwargs on the rigid plant (the ``pymunk_*`` rows of the default suite)."""

    def key(sc: Scenario) -> str:
        kw = {k: v for k, v in sc.env_kwargs.items() if k != "plant"}
        return json.dumps([sc.env_id, list(sc.seeds), kw], sort_keys=True, default=str)

    rigid = {key(sc): sc for sc in scenarios if sc.env_kwargs.get("plant", "rigid") == "rigid"}
    return [
        (rigid[key(sc)], sc)
        for sc in scenarios
        if sc.env_kwargs.get("plant") == "pymunk" and key(sc) in rigid
    ]


def sim_to_sim_gap(
    entries: Sequence[Entry], scenarios: Sequence[Scenario], policies: Sequence[str]
) -> list[dict[str, Any]]:
    """Per pair and policy: the headline metric on each plant, the gap (pymunk − rigid) and
    the failed episodes on each; pairs where the policy did not run on both are left out."""
    cell = {(e.scenario, e.policy): e for e in entries}
    rows = []
    for rig, pym in sim_to_sim_pairs(scenarios):
        for pol in policies:
            a, b = cell.get((rig.name, pol)), cell.get((pym.name, pol))
            if a is None or b is None or a.status != "ok" or b.status != "ok":
                continue
            ra, rb = a.stats[_m.HEADLINE][0], b.stats[_m.HEADLINE][0]
            rows.append(
                {
                    "rigid": rig.name,
                    "pymunk": pym.name,
                    "policy": pol,
                    "rigid_value": ra,
                    "pymunk_value": rb,
                    "gap": rb - ra,
                    "rigid_failed": a.failed,
                    "pymunk_failed": b.failed,
                    "episodes": b.episodes,
                }
            )
    return rows


# -- running ---------------------------------------------------------------------------------
def run_bench(
    suite: str,
    scenarios: Sequence[Scenario],
    policies: Sequence[Any],
    *,
    n_jobs: int = 1,
    progress: Callable[[int], Any] | None = None,
    notes: Sequence[str] = (),
    backend: Any = None,
    store: Any = None,
    rerun_series: bool = True,
) -> BenchResult:
    """Evaluate every policy on every scenario and seed; errors are recorded, not raised.

    ``backend`` (:mod:`nh_envs.bench.backends`; default ``LocalBackend(n_jobs)``) runs the
    episodes; a ``store`` (:class:`~nh_envs.bench.results_store.ResultsStore`) gets each one as
    it finishes, and the episodes it already holds are not run again (``rerun_series``: except
    the first seed of each pair, whose time series the plots need).
    """
    names = [p.name for p in policies]
    if len(set(names)) != len(names):
        raise ValueError(f"policy names repeat: {names}")
    t0 = time.perf_counter()
    jobs = iter_jobs(scenarios, policies, keep_series="first")
    run_on = backend if backend is not None else LocalBackend(n_jobs)
    episodes = execute(jobs, run_on, store, progress, rerun_series)
    notes = list(notes)
    if store is not None and store.restored:
        notes.append(
            f"{store.restored} of {len(jobs)} episodes were read from {store.path} (--resume); "
            "the wall time is this run's"
        )
    entries = aggregate(episodes, scenarios, names)
    return BenchResult(
        suite,
        list(scenarios),
        list(policies),
        episodes,
        entries,
        time.perf_counter() - t0,
        list(notes),
    )


# -- writing ----------------------------------------------------------------------------------
#: what :func:`write_results` writes into ``out``, and the plots folder in it
CSV_NAME, MD_NAME, RUN_NAME, PLOTS_DIR = "leaderboard.csv", "leaderboard.md", "run.json", "plots"
#: the plots of a scenario (``<name>_<kind>.png``) and the bar charts (``<metric>.png``)
_PLOT_KINDS = ("trajectory", "error", "torque")
_BAR_METRICS = ("rmse_pos", "rmse_pos_ss")


def _fmt(x: float) -> str:
    if not math.isfinite(x):
        return "nan" if math.isnan(x) else ("inf" if x > 0 else "-inf")
    if x == 0:
        return "0"
    if 1e-2 <= abs(x) < 1e4:
        return f"{x:.3g}"
    return f"{x:.2e}"


def _cell(st: tuple[float, float, float], ci: bool = True) -> str:
    mean, lo, hi = st
    if not ci or lo == hi or not math.isfinite(lo):
        return _fmt(mean)
    return f"{_fmt(mean)} [{_fmt(lo)}, {_fmt(hi)}]"


def write_csv(entries: Sequence[Entry], path: str) -> None:
    """``leaderboard.csv``: one row per (scenario, policy) with mean, lo, hi of every metric."""
    cols = ["scenario", "group", "policy", "status", "rank", "episodes", "failed"]
    for k in _m.METRICS:
        cols += [f"{k}_mean", f"{k}_lo", f"{k}_hi"]
    cols.append("reason")
    with open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(cols)
        for e in entries:
            row: list[Any] = [
                e.scenario,
                e.group,
                e.policy,
                e.status,
                "" if not e.ranked else f"{e.rank:g}",
                e.episodes,
                e.failed,
            ]
            for k in _m.METRICS:
                st = e.stats.get(k)
                row += ["", "", ""] if st is None else [repr(v) for v in st]
            row.append(e.reason)
            w.writerow(row)


def _md_escape(s: str) -> str:
    return s.replace("|", "\\|").replace("\n", " ")


def write_markdown(res: BenchResult, path: str, command: str, plots: Sequence[str] = ()) -> None:
    """``leaderboard.md``: the summary of mean ranks, the headline pivot and the full table."""
    names = [p.name for p in res.policies]
    seeds = sorted({s for sc in res.scenarios for s in sc.seeds})
    lines = [
        f"# nh-envs leaderboard: suite `{res.suite}`",
        "",
        f"Produced by `{command}` in {res.wall_time_s:.0f} s. "
        f"{len(res.scenarios)} scenarios × {len(names)} policies, one episode per seed "
        f"(seeds {seeds[0]}-{seeds[-1]}); mean over the seeds with a 95 % bootstrap interval.",
        f"Ranked per scenario on `{_m.HEADLINE}` (RMS position error over the last 25 % of "
        "the episode), after the number of failed episodes (terminated early); ties share the "
        "average rank. `n/a`: the policy cannot run the scenario.",
        "",
    ]
    for note in res.notes:
        lines += [f"> {note}", ""]
    lines += [
        "## Summary: mean rank per policy",
        "",
        "Each policy's mean rank is over the scenarios it can run ('scenarios ranked'): "
        "compare policies with similar coverage.",
        "",
        "| policy | mean rank | scenarios ranked | wins | failed episodes | n/a | errors |",
        "|---|---:|---:|---:|---:|---:|---:|",
    ]
    for r in summary(res.entries, names):
        mr = "–" if math.isnan(r["mean_rank"]) else f"{r['mean_rank']:.2f}"
        lines.append(
            f"| {r['policy']} | {mr} | {r['scenarios']} | {r['wins']} | "
            f"{r['failed_episodes']} | {r['not_applicable']} | {r['errors']} |"
        )
    cell = {(e.scenario, e.policy): e for e in res.entries}
    lines += [
        "",
        f"## `{_m.HEADLINE}` [m] per scenario (mean; rank in brackets; F = failed episodes)",
        "",
        "| scenario | group | " + " | ".join(names) + " |",
        "|---|---|" + "---:|" * len(names),
    ]
    for sc in res.scenarios:
        cells = []
        for p in names:
            e = cell[(sc.name, p)]
            if e.status != "ok":
                cells.append(e.status)
                continue
            txt = f"{_fmt(e.stats[_m.HEADLINE][0])} ({e.rank:g})"
            if e.failed:
                txt += f" F{e.failed}/{e.episodes}"
            cells.append(f"**{txt}**" if e.rank == 1.0 else txt)
        lines.append(f"| {sc.name} | {sc.group} | " + " | ".join(cells) + " |")
    gaps = sim_to_sim_gap(res.entries, res.scenarios, names)
    if gaps:
        lines += [
            "",
            f"## Sim-to-sim gap: `{_m.HEADLINE}` [m] on the pymunk plant − on the "
            "rigid plant (same scenario and seeds; F = failed episodes)",
            "",
            "| scenario | policy | rigid | pymunk | gap | F rigid | F pymunk |",
            "|---|---|---:|---:|---:|---:|---:|",
        ]
        for g in gaps:
            lines.append(
                f"| {g['rigid']} | {g['policy']} | {_fmt(g['rigid_value'])} | "
                f"{_fmt(g['pymunk_value'])} | {_fmt(g['gap'])} | {g['rigid_failed']} | "
                f"{g['pymunk_failed']} |"
            )
    head = [f"{k} [{_UNITS[k]}]" if k in _UNITS else k for k in LEADERBOARD_METRICS]
    lines += [
        "",
        "## Every metric (mean [95 % interval] over the seeds)",
        "",
        "| scenario | policy | rank | " + " | ".join(head) + " |",
        "|---|---|---:|" + "---:|" * len(head),
    ]
    for e in res.entries:
        if e.status == "ok":
            vals = [
                _cell(e.stats[k], ci=k not in ("failed", "step_cost_us"))
                for k in LEADERBOARD_METRICS
            ]
            lines.append(f"| {e.scenario} | {e.policy} | {e.rank:g} | " + " | ".join(vals) + " |")
        else:
            vals = [e.status] + [""] * (len(head) - 1)
            lines.append(f"| {e.scenario} | {e.policy} | – | " + " | ".join(vals) + " |")
    problems = [e for e in res.entries if e.status == "error" or e.failed]
    if problems:
        lines += ["", "## Failures and errors", ""]
        for e in problems:
            what = "error" if e.status == "error" else f"{e.failed}/{e.episodes} failed"
            lines.append(f"* `{e.scenario}` / `{e.policy}` ({what}): {_md_escape(e.reason)}")
    if plots:
        lines += ["", "## Plots", ""]
        for metric in _BAR_METRICS:
            bars = [p for p in plots if os.path.basename(p) == f"{metric}.png"]
            lines += [f"![{metric} per scenario and policy]({p})" for p in bars]
        lines += ["", "| scenario | trajectories | error | torques |", "|---|---|---|---|"]
        for sc in res.scenarios:
            links = []
            for kind in _PLOT_KINDS:
                hit = [p for p in plots if os.path.basename(p) == f"{sc.name}_{kind}.png"]
                links.append(f"[{kind}]({hit[0]})" if hit else "–")
            lines.append(f"| {sc.name} | " + " | ".join(links) + " |")
    lines += [
        "",
        "## Scenarios",
        "",
        "| scenario | env id | kwargs | seeds | description |",
        "|---|---|---|---|---|",
    ]
    for sc in res.scenarios:
        kw = json.dumps(sc.env_kwargs, sort_keys=True)
        lines.append(
            f"| {sc.name} | `{sc.env_id}` | `{_md_escape(kw)}` | "
            f"{', '.join(map(str, sc.seeds))} | {_md_escape(sc.description)} |"
        )
    with open(path, "w", encoding="utf-8") as fh:
        fh.write("\n".join(lines) + "\n")


def _git(*args: str) -> str | None:
    here = os.path.dirname(os.path.abspath(__file__))
    try:
        out = subprocess.run(
            ["git", *args], cwd=here, capture_output=True, text=True, timeout=10, check=True
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip()


def _versions() -> dict[str, str]:
    import importlib.metadata as md

    out = {"python": platform.python_version(), "platform": platform.platform()}
    for dist in (
        "nh-envs",
        "numpy",
        "gymnasium",
        "matplotlib",
        "pygame",
        "pymunk",
        "stable-baselines3",
        "torch",
    ):
        try:
            out[dist] = md.version(dist)
        except md.PackageNotFoundError:
            continue
    return out


def _source(policy: Any) -> str:
    """What run.json records as a policy's source: a name or path, else a type name."""
    src = getattr(policy, "source", policy)
    return src if isinstance(src, str) else type(src).__name__


def write_run_json(
    res: BenchResult, path: str, command: str, argv: Sequence[str], n_jobs: int
) -> None:
    """``run.json``: versions, git commit, suite, seeds, policies, command line, timing."""
    commit = _git("rev-parse", "HEAD")
    dirty = _git("status", "--porcelain")
    doc = {
        "command": command,
        "argv": list(argv),
        "suite": res.suite,
        "scenarios": [sc.to_dict() for sc in res.scenarios],
        "seeds": {sc.name: list(sc.seeds) for sc in res.scenarios},
        "policies": [
            {
                "name": p.name,
                "kind": getattr(p, "kind", type(p).__name__),
                "observation_mode": p.observation_mode,
                "tasks": None if p.tasks is None else list(p.tasks),
                "source": _source(p),
            }
            for p in res.policies
        ],
        "git_commit": commit,
        "git_dirty": None if dirty is None else bool(dirty),
        "versions": _versions(),
        "n_jobs": n_jobs,
        "cpu_count": os.cpu_count(),
        "wall_time_s": round(res.wall_time_s, 2),
        "episodes": len(res.episodes),
        "status_counts": {
            s: sum(1 for e in res.episodes if e.status == s)
            for s in ("ok", "failed", "not_applicable", "error")
        },
        "errors": [
            {"scenario": e.scenario, "policy": e.policy, "seed": e.seed, "reason": e.reason}
            for e in res.errors
        ],
        "notes": res.notes,
        "headline_metric": _m.HEADLINE,
    }
    with open(path, "w", encoding="utf-8") as fh:
        json.dump(doc, fh, indent=2, default=str)
        fh.write("\n")


def result_files(scenarios: Sequence[str], plots: bool = True) -> list[str]:
    """The paths, relative to ``out``, that :func:`write_results` may write for a suite with
    these scenario names (every plot a scenario can have): what ``nh-envs bench`` checks in
    ``--out`` before the run."""
    files = [CSV_NAME, MD_NAME, RUN_NAME]
    if plots:
        files += [f"{PLOTS_DIR}/{sc}_{kind}.png" for sc in scenarios for kind in _PLOT_KINDS]
        files += [f"{PLOTS_DIR}/{metric}.png" for metric in _BAR_METRICS]
    return files


def write_results(
    res: BenchResult,
    out: str,
    *,
    command: str,
    argv: Sequence[str],
    n_jobs: int = 1,
    plots: bool = True,
    progress: Callable[[int], Any] | None = None,
) -> dict[str, Any]:
    """Write leaderboard.csv, run.json, (``plots``) the PNGs and leaderboard.md into ``out``.

    ``command`` is the command line shown in the Markdown; ``argv`` goes to run.json. The CSV
    and run.json come first, so they are there even if plotting fails. Only these files
    (:func:`result_files`) are written: any other file in ``out`` is left alone.

    Returns the written paths: ``{"csv", "md", "run", "plots": [...]}``.
    """
    os.makedirs(out, exist_ok=True)
    paths: dict[str, Any] = {
        "csv": os.path.join(out, CSV_NAME),
        "md": os.path.join(out, MD_NAME),
        "run": os.path.join(out, RUN_NAME),
        "plots": [],
    }
    write_csv(res.entries, paths["csv"])
    write_run_json(res, paths["run"], command, argv, n_jobs)
    if plots:
        from .plots import plot_bench

        paths["plots"] = plot_bench(
            res, os.path.join(out, PLOTS_DIR), n_jobs=n_jobs, progress=progress
        )
    rel = [os.path.relpath(p, out) for p in paths["plots"]]
    write_markdown(res, paths["md"], command, rel)
    return paths
