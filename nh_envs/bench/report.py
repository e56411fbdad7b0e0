"""The leaderboard's files (``nh-envs bench``): leaderboard.csv, leaderboard.md, run.json,
aggregate.csv, aggregate.md (:mod:`nh_envs.bench.aggregates`) and plots.

:func:`write_results` writes a :class:`~nh_envs.bench.leaderboard.BenchResult` into a folder in
this order: the CSV and run.json first, then the plots, then the Markdown (so a plotting
failure loses no numbers); :func:`result_files` lists what it may write (``nh-envs bench``
checks ``--out`` against it before any work).
"""

from __future__ import annotations

import csv
import json
import math
import os
import platform
import subprocess
from collections.abc import Callable, Sequence
from typing import Any

from ..evaluation import metrics as _m
from . import aggregates as _agg
from .aggregate_plots import PLOT_FILES as _AGG_PLOTS
from .leaderboard import LEADERBOARD_METRICS, BenchResult, Entry, sim_to_sim_gap, summary
from .numerics import numerics
from .protocol import RESOLUTION

__all__ = ["write_csv", "write_markdown", "write_run_json", "write_results", "result_files"]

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
    cols += [f"{_m.HEADLINE}_iqm", f"{_m.HEADLINE}_iqm_lo", f"{_m.HEADLINE}_iqm_hi"]
    cols += ["training_seeds", "reason"]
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
            row += [repr(v) for v in e.iqm] if e.status == "ok" else ["", "", ""]
            row.append(len({s for s in e.training_seeds if s is not None}) or "")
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
        f"{len(res.scenarios)} scenarios × {len(names)} policies, one episode per evaluation "
        f"seed (seeds {seeds[0]}-{seeds[-1]}) and, for a learned policy, per training seed; "
        "a row pools every run. Ranked per scenario on the IQM of "
        f"`{_m.HEADLINE}` (RMS position error over the last 25 % of the episode), after the "
        "fraction of failed episodes (terminated early): a policy ranks above another only if "
        f"its IQM is lower by more than the tracking resolution ({RESOLUTION * 1e3:g} mm) and "
        "the 95 % interval of the difference excludes zero; otherwise they tie and share the "
        'average rank (docs/benchmarks.md, "The protocol"). A win: clearly better than every '
        "other policy. `n/a`: the policy cannot run the scenario. The interval estimates per "
        f"group are in [{_agg.MD_NAME}]({_agg.MD_NAME}).",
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
        f"## `{_m.HEADLINE}` [m] per scenario (IQM over every run; rank in brackets; "
        "bold: a win; F = failed episodes)",
        "",
    ]

    def headline_cell(e: Entry) -> str:
        if e.status != "ok":
            return e.status
        txt = f"{_fmt(e.iqm[0])} ({e.rank:g})"
        if e.failed:
            txt += f" F{e.failed}/{e.episodes}"
        return f"**{txt}**" if e.rank == 1.0 else txt

    lines += _agg.md_table(
        ["scenario", "group"],
        names,
        (
            [sc.name, sc.group, *(headline_cell(cell[(sc.name, p)]) for p in names)]
            for sc in res.scenarios
        ),
    )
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
        "## Every metric (mean [95 % interval] over every run)",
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
        for f in _AGG_PLOTS:
            lines += [f"![{f}]({p})" for p in plots if os.path.basename(p) == f]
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
        "numerics": numerics(),  # CPU, SIMD dispatch: what decides the last bits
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
        # the protocol (docs/benchmarks.md): the split, every training seed, the resolution
        "split": res.suite
        if res.suite in ("dev", "test")
        else ("dev" if res.suite == "default" else None),
        "training_seeds": {
            p.name: sorted(
                {
                    e.training_seed
                    for e in res.episodes
                    if e.policy == p.name and e.training_seed is not None
                }
            )
            for p in res.policies
        },
        "resolution_m": RESOLUTION,
        "score_reference_m": res.reference,
    }
    with open(path, "w", encoding="utf-8") as fh:
        json.dump(doc, fh, indent=2, default=str)
        fh.write("\n")


def result_files(scenarios: Sequence[str], plots: bool = True) -> list[str]:
    """The paths, relative to ``out``, that :func:`write_results` may write for a suite with
    these scenario names (every plot a scenario can have): what ``nh-envs bench`` checks in
    ``--out`` before the run."""
    files = [CSV_NAME, MD_NAME, RUN_NAME, _agg.CSV_NAME, _agg.MD_NAME]
    if plots:
        files += [f"{PLOTS_DIR}/{f}" for f in _AGG_PLOTS]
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
    agg = _agg.compute(res)
    paths["aggregate_csv"] = os.path.join(out, _agg.CSV_NAME)
    paths["aggregate_md"] = os.path.join(out, _agg.MD_NAME)
    _agg.write_csv(agg, paths["aggregate_csv"])
    agg_plots: list[str] = []
    if plots:
        from .aggregate_plots import plot_aggregates
        from .plots import plot_bench

        agg_plots = plot_aggregates(agg, res.entries, os.path.join(out, PLOTS_DIR))
        paths["plots"] = (
            plot_bench(res, os.path.join(out, PLOTS_DIR), n_jobs=n_jobs, progress=progress)
            + agg_plots
        )
    rel = [os.path.relpath(p, out) for p in paths["plots"]]
    _agg.write_markdown(
        agg,
        paths["aggregate_md"],
        suite=res.suite,
        command=command,
        plots=[os.path.relpath(p, out) for p in agg_plots],
    )
    write_markdown(res, paths["md"], command, rel)
    return paths
