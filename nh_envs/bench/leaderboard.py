"""The benchmark runner and its leaderboard (``nh-envs bench``): episodes -> ranked entries.

:mod:`nh_envs.bench.report` writes them (CSV, Markdown, run.json, plots).

:func:`run_bench` evaluates every policy on every scenario of a suite (one episode per seed,
``n_jobs`` processes or Ray tasks, :mod:`nh_envs.bench.backends`; finished episodes are
written to ``episodes.jsonl`` as they finish, :mod:`nh_envs.bench.results_store`),
:func:`aggregate` turns the episodes into one :class:`Entry` per
(scenario, policy): the mean and a 95 % bootstrap interval over the seeds of every metric, and
the IQM of ``rmse_pos_ss`` with its stratified-bootstrap interval over every run (training
seed × evaluation seed: a learned policy's name expands to its shipped training seeds,
:mod:`nh_envs.bench.seeds`), and the policy's rank in the scenario. Ranking
(docs/benchmarks.md, "The protocol"; :mod:`nh_envs.bench.protocol`): among the policies that can
run the scenario, one ranks above another only if it is *clearly* better: fewer failed runs
(:func:`~nh_envs.bench.protocol.failed_run`), or an IQM ``rmse_pos_ss`` lower by more than the
tracking resolution with a 95 % interval of the difference that excludes zero; otherwise they
tie and share the average rank.
The summary gives each policy's mean rank over the scenarios it was ranked in (with that count,
its wins, clear of every other policy, and its failed episodes).
Policies that cannot run a scenario appear as ``n/a``; a policy that raised appears as
``error`` with its message (and ``nh-envs bench`` exits non-zero).
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

from ..evaluation import EpisodeResult, iter_jobs
from ..evaluation import metrics as _m
from . import seeds as _seeds
from . import stats as _stats
from .backends import LocalBackend, execute
from .protocol import MIN_PROGRESS, Cell, failed_run, rank_cells
from .reference import ZeroTorque, reference_errors
from .suites import Scenario

__all__ = [
    "Entry",
    "BenchResult",
    "aggregate",
    "rank_entries",
    "summary",
    "run_bench",
    "LEADERBOARD_METRICS",
    "sim_to_sim_pairs",
    "sim_to_sim_gap",
]

#: the columns of the Markdown table (all metrics are in the CSV)
LEADERBOARD_METRICS = (_m.HEADLINE, *(m for m in _m.METRICS if m != _m.HEADLINE))


@dataclass
class Entry:
    """One (scenario, policy) cell of the leaderboard."""

    scenario: str
    group: str
    policy: str
    status: str  # "ok" | "n/a" | "error"
    episodes: int = 0
    #: runs the protocol counts as failed: the env ended them early, or they drove less than
    #: MIN_PROGRESS of the asked distance (:func:`nh_envs.bench.protocol.failed_run`)
    failed: int = 0
    stats: dict[str, tuple[float, float, float]] = field(default_factory=dict)
    rank: float = math.nan
    reason: str = ""
    #: every run's ``rmse_pos_ss`` (training seed × episode, in that order) [m]
    values: tuple[float, ...] = ()
    #: the training seed of each run (``None``: a policy without training seeds)
    training_seeds: tuple[int | None, ...] = ()
    #: the IQM of ``values`` and its 95 % stratified-bootstrap interval [m]
    iqm: tuple[float, float, float] = (math.nan, math.nan, math.nan)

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
    #: the weak reference of the normalized score per scenario [m] (:mod:`.reference`)
    reference: dict[str, float] = field(default_factory=dict)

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
            eps = sorted(by.get((sc.name, pol), []), key=lambda e: (e.training_seed or 0, e.seed))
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
                fails = [e for e in runs if failed_run(e.status, e.metrics)]
                values = tuple(float(e.metrics[_m.HEADLINE]) for e in runs)
                finite = [v if math.isfinite(v) else math.inf for v in values]
                iqm = (
                    _stats.iqm_estimate([finite], seed=boot_seed).as_tuple()
                    if all(math.isfinite(v) for v in finite)
                    else (math.inf, math.inf, math.inf)
                )
                entries.append(
                    Entry(
                        sc.name,
                        sc.group,
                        pol,
                        "ok",
                        len(runs),
                        len(fails),
                        stats,
                        reason=_fail_reason(fails[0]) if fails else "",
                        values=values,
                        training_seeds=tuple(e.training_seed for e in runs),
                        iqm=iqm,
                    )
                )
    rank_entries(entries)
    return entries


def _fail_reason(ep: EpisodeResult) -> str:
    if ep.status == "failed":
        return ep.reason
    return f"progress {float(ep.metrics.get('progress', math.nan)):.2f} < {MIN_PROGRESS:g}"


def rank_entries(entries: Sequence[Entry], seed: int = 0) -> None:
    """Set ``Entry.rank`` per scenario (module docstring; :func:`nh_envs.bench.protocol.
    rank_cells`); unranked entries keep NaN."""
    scen: dict[str, list[Entry]] = {}
    for e in entries:
        if e.status == "ok":
            scen.setdefault(e.scenario, []).append(e)
    for group in scen.values():
        cells = [Cell(e.policy, e.values, e.failed) for e in group]
        ranks = rank_cells(cells, seed=seed)
        for e in group:
            e.rank = ranks[e.policy]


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
    reference: bool = True,
) -> BenchResult:
    """Evaluate every policy on every scenario and seed; errors are recorded, not raised.

    ``backend`` (:mod:`nh_envs.bench.backends`; default ``LocalBackend(n_jobs)``) runs the
    episodes; a ``store`` (:class:`~nh_envs.bench.results_store.ResultsStore`) gets each one as
    it finishes, and the episodes it already holds are not run again (``rerun_series``: except
    the first seed of each pair, whose time series the plots need). A policy with training
    seeds runs every seed (:mod:`nh_envs.bench.seeds`); with ``reference`` the zero-torque
    reference of the normalized score runs too (:mod:`nh_envs.bench.reference`).
    """
    names = [p.name for p in policies]
    if len(set(names)) != len(names):
        raise ValueError(f"policy names repeat: {names}")
    t0 = time.perf_counter()
    runs = _seeds.expand(policies)  # every training seed of a learned policy
    jobs = _seeds.series_jobs(iter_jobs(scenarios, runs, keep_series="first"), runs)
    if reference:  # the normalized score's weak reference, beside the policies
        jobs += iter_jobs(scenarios, [ZeroTorque()], keep_series="none")
    run_on = backend if backend is not None else LocalBackend(n_jobs)
    episodes = _seeds.relabel(jobs, execute(jobs, run_on, store, progress, rerun_series))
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
        reference_errors(episodes, scenarios),
    )
