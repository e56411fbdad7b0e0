"""The bench's interval estimates beside the leaderboard: ``aggregate.md`` and ``aggregate.csv``.

From a :class:`~nh_envs.bench.leaderboard.BenchResult` (docs/benchmarks.md, "The protocol"):

* every run (training seed × evaluation episode) gets its normalized score
  (:func:`nh_envs.bench.protocol.score`, against the scenario's weak reference; a run is
  failed as :func:`nh_envs.bench.protocol.failed_run` says);
* per group of scenarios and policy: the IQM score over the group's scenarios × runs, with its
  stratified-bootstrap 95 % interval (the scenarios are the strata: Agarwal et al. 2021).
  The groups are ``all``, ``perturbed`` (:data:`~nh_envs.bench.protocol.PERTURBED_GROUPS`)
  and each suite group; a policy counts on the scenarios it can run;
* per group: the probability of improvement, with its interval, of each learned policy over
  each classical one and over the best classical policy of each scenario (the classical
  policy with the highest IQM score there, chosen after the fact: the strictest opponent);
* per policy: the performance profile over every scenario it ran.

:func:`compute` does the numbers, :func:`write_csv` and :func:`write_markdown` the files
(``aggregate.csv`` has one row per number: ``table`` is ``iqm_score``, ``poi`` or
``profile``).
"""

from __future__ import annotations

import csv
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..evaluation import metrics as _m
from . import stats
from .protocol import PERTURBED_GROUPS, RESOLUTION, episode_scores, failed_run, is_learned

__all__ = [
    "Aggregates",
    "compute",
    "write_csv",
    "write_markdown",
    "BEST_CLASSICAL",
    "CSV_NAME",
    "MD_NAME",
    "TAUS",
]

CSV_NAME, MD_NAME = "aggregate.csv", "aggregate.md"
#: the opponent "best classical policy of each scenario" in the probability of improvement
BEST_CLASSICAL = "best_classical"
#: the score thresholds of the performance profiles
TAUS = np.linspace(0.0, 1.0, 41)


@dataclass
class Aggregates:
    """What :func:`compute` returns (module docstring)."""

    groups: dict[str, list[str]]  # group -> its scenarios, "all" and "perturbed" first
    policies: list[str]
    learned: list[str]
    classical: list[str]
    #: (scenario, policy) -> every run's score
    scores: dict[tuple[str, str], np.ndarray]
    #: (group, policy) -> IQM score estimate and the number of scenarios
    iqm: dict[tuple[str, str], tuple[stats.Estimate, int]] = field(default_factory=dict)
    #: (group, learned, opponent) -> P(learned > opponent) estimate and the scenarios
    poi: dict[tuple[str, str, str], tuple[stats.Estimate, int]] = field(default_factory=dict)
    #: policy -> (profile, lo, hi) at :data:`TAUS`
    profiles: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]] = field(default_factory=dict)
    #: scenario -> the best classical policy there
    best_classical: dict[str, str] = field(default_factory=dict)


def _groups(scenarios: Sequence[Any]) -> dict[str, list[str]]:
    out: dict[str, list[str]] = {
        "all": [sc.name for sc in scenarios],
        "perturbed": [sc.name for sc in scenarios if sc.group in PERTURBED_GROUPS],
    }
    for sc in scenarios:
        out.setdefault(sc.group or "(none)", []).append(sc.name)
    return {g: names for g, names in out.items() if names}


def _scores(res: Any) -> dict[tuple[str, str], np.ndarray]:
    runs: dict[tuple[str, str], list[Any]] = {}
    for ep in res.episodes:
        if ep.applicable:
            runs.setdefault((ep.scenario, ep.policy), []).append(ep)
    out = {}
    names = {p.name for p in res.policies}
    for (sc, pol), eps in runs.items():
        if pol not in names or sc not in res.reference:
            continue
        s = episode_scores(
            [float(e.metrics.get(_m.HEADLINE, math.nan)) for e in eps],
            [failed_run(e.status, e.metrics) for e in eps],
            res.reference[sc],
        )
        if np.all(np.isfinite(s)):
            out[(sc, pol)] = s
    return out


def compute(res: Any, *, n_boot: int = stats.N_BOOT, seed: int = 0) -> Aggregates:
    """Every estimate of the module docstring from a bench result."""
    names = [p.name for p in res.policies]
    learned = [p.name for p in res.policies if is_learned(p)]
    classical = [n for n in names if n not in learned]
    agg = Aggregates(_groups(res.scenarios), names, learned, classical, _scores(res))
    sc_all = agg.groups["all"]
    for sc in sc_all:
        cands = [(stats.iqm(agg.scores[(sc, c)]), c) for c in classical if (sc, c) in agg.scores]
        if cands:
            agg.best_classical[sc] = max(cands, key=lambda vc: (vc[0], -classical.index(vc[1])))[1]
    for g, scs in agg.groups.items():
        for pol in names:
            tasks = [agg.scores[(s, pol)] for s in scs if (s, pol) in agg.scores]
            if tasks:
                agg.iqm[(g, pol)] = (
                    stats.iqm_estimate(tasks, n_boot=n_boot, seed=seed),
                    len(tasks),
                )
        for a in learned:
            for b in [*classical, BEST_CLASSICAL]:
                pairs = []
                for s in scs:
                    opp = agg.best_classical.get(s) if b == BEST_CLASSICAL else b
                    if (s, a) in agg.scores and opp is not None and (s, opp) in agg.scores:
                        pairs.append((agg.scores[(s, a)], agg.scores[(s, opp)]))
                if pairs:
                    est = stats.poi_estimate(
                        [x for x, _ in pairs], [y for _, y in pairs], n_boot=n_boot, seed=seed
                    )
                    agg.poi[(g, a, b)] = (est, len(pairs))
    for pol in names:
        tasks = [agg.scores[(s, pol)] for s in sc_all if (s, pol) in agg.scores]
        if tasks:
            agg.profiles[pol] = stats.performance_profile(tasks, TAUS, n_boot=n_boot, seed=seed)
    return agg


def write_csv(agg: Aggregates, path: str) -> None:
    """``aggregate.csv`` (module docstring)."""
    cols = ["table", "group", "policy", "opponent", "tau", "value", "lo", "hi", "scenarios"]
    with open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(cols)
        for (g, pol), (e, n) in agg.iqm.items():
            w.writerow(["iqm_score", g, pol, "", "", repr(e.value), repr(e.lo), repr(e.hi), n])
        for (g, a, b), (e, n) in agg.poi.items():
            w.writerow(["poi", g, a, b, "", repr(e.value), repr(e.lo), repr(e.hi), n])
        for pol, (prof, lo, hi) in agg.profiles.items():
            for t, v, l, h in zip(TAUS, prof, lo, hi):
                w.writerow(
                    [
                        "profile",
                        "all",
                        pol,
                        "",
                        f"{t:g}",
                        repr(float(v)),
                        repr(float(l)),
                        repr(float(h)),
                        "",
                    ]
                )


def _est(e: stats.Estimate) -> str:
    return f"{e.value:.3f} [{e.lo:.3f}, {e.hi:.3f}]"


def _poi_cell(e: stats.Estimate) -> str:
    txt = _est(e)
    if e.lo > 0.5:
        return f"**{txt}**"  # better, the interval above ½
    return txt


def md_table(
    head: Sequence[str], numeric: Sequence[str], rows: Iterable[Sequence[str]]
) -> list[str]:
    """The lines of a markdown table: the header cells ``head`` (left-aligned columns), then
    ``numeric`` (right-aligned), then one line per row of cells."""
    cells = [*head, *numeric]
    lines = ["| " + " | ".join(cells) + " |", "|" + "---|" * len(head) + "---:|" * len(numeric)]
    return lines + ["| " + " | ".join(row) + " |" for row in rows]


def write_markdown(
    agg: Aggregates, path: str, *, suite: str, command: str, plots: Sequence[str] = ()
) -> None:
    """``aggregate.md``: the IQM scores per group, the probability-of-improvement matrices."""
    groups = list(agg.groups)
    lines = [
        f"# nh-envs aggregate: suite `{suite}`",
        "",
        f"Produced by `{command}`. Interval estimates of Agarwal et al. (2021) over every run "
        "(training seed × evaluation episode), stratified by scenario, 95 % percentile "
        f"bootstrap ({stats.N_BOOT} replicates). Score per episode: 0 at the scenario's "
        f"zero-torque error, 1 at the tracking resolution ({RESOLUTION * 1e3:g} mm), log scale "
        'of `rmse_pos_ss`, clipped; a failed episode scores 0 (docs/benchmarks.md, "The '
        'protocol").',
        "",
        "## IQM score per group (higher is better; in brackets the 95 % interval; "
        "(n) scenarios the policy ran)",
        "",
    ]
    order = sorted(
        agg.policies,
        key=lambda p: -(agg.iqm[("all", p)][0].value if ("all", p) in agg.iqm else -1.0),
    )

    def iqm_cell(g: str, pol: str) -> str:
        hit = agg.iqm.get((g, pol))
        return "–" if hit is None else f"{_est(hit[0])} ({hit[1]})"

    lines += md_table(
        ["policy"],
        groups,
        (
            [
                pol + (" (learned)" if pol in agg.learned else ""),
                *(iqm_cell(g, pol) for g in groups),
            ]
            for pol in order
        ),
    )
    opponents = [*agg.classical, BEST_CLASSICAL]

    def poi_cell(g: str, a: str, b: str) -> str:
        hit = agg.poi.get((g, a, b))
        return "–" if hit is None else _poi_cell(hit[0])

    if agg.learned:
        for g in ("perturbed", "all"):
            if g not in agg.groups:
                continue
            lines += [
                "",
                f"## Probability of improvement, group `{g}`: P(learned row > classical column)",
                "",
                "Per scenario the probability that a run of the row scores above a run of the "
                "column (ties ½), averaged over the scenarios both ran; bold: the interval's "
                f"lower bound above 0.5. `{BEST_CLASSICAL}`: the classical policy with the "
                "highest IQM score in each scenario.",
                "",
            ]
            lines += md_table(
                ["learned"],
                opponents,
                ([a, *(poi_cell(g, a, b) for b in opponents)] for a in agg.learned),
            )
        lines += [
            "",
            f"## Probability of improvement over `{BEST_CLASSICAL}`, per group",
            "",
        ]
        lines += md_table(
            ["learned"],
            groups,
            ([a, *(poi_cell(g, a, BEST_CLASSICAL) for g in groups)] for a in agg.learned),
        )
    if agg.best_classical:
        lines += ["", "## The best classical policy per scenario", ""]
        lines += [f"* `{s}`: {p}" for s, p in agg.best_classical.items()]
    if plots:
        lines += ["", "## Plots", ""]
        lines += [f"![{p}]({p})" for p in plots]
    with open(path, "w", encoding="utf-8") as fh:
        fh.write("\n".join(lines) + "\n")
