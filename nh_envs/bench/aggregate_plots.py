"""The pictures of the interval estimates (:mod:`nh_envs.bench.aggregates`), in the style of
Agarwal et al. (2021): what replaces the 41-scenario bar chart in the README.

* ``iqm_scores.png``: the IQM score per policy with its 95 % interval, one panel per group
  (``all``, ``perturbed``, then each suite group); learned policies in orange, classical blue;
* ``performance_profile.png``: the fraction of runs scoring above τ, per policy, with its
  interval as a band;
* ``score_heatmap.png``: the IQM score of every (scenario, policy); ``★`` a win (clearly
  better than every other policy), ``=`` tied for the top (no policy clearly better), blank
  grey: the policy cannot run the scenario.

matplotlib through its object-oriented API on the Agg canvas (:mod:`nh_envs.bench.plots`).
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from typing import Any

import numpy as np

from . import stats
from .aggregates import TAUS, Aggregates
from .plots import _figure, _save, policy_colors
from .protocol import Cell, standing

__all__ = ["plot_iqm_scores", "plot_profiles", "plot_heatmap", "plot_aggregates", "PLOT_FILES"]

PLOT_FILES = ("iqm_scores.png", "performance_profile.png", "score_heatmap.png")
_LEARNED, _CLASSICAL = "tab:orange", "tab:blue"


def _order(agg: Aggregates) -> list[str]:
    """Policies by their ``all`` IQM score, best on top."""

    def key(p: str) -> float:
        hit = agg.iqm.get(("all", p))
        return hit[0].value if hit else -1.0

    return sorted(agg.policies, key=key)


def plot_iqm_scores(agg: Aggregates, path: str, ncol: int = 5) -> str:
    """One panel per group that any policy ran (module docstring)."""
    groups = [g for g in agg.groups if any((g, p) in agg.iqm for p in agg.policies)]
    pols = _order(agg)
    ncol = max(1, min(ncol, len(groups)))
    nrow = math.ceil(len(groups) / ncol)
    fig = _figure((2.6 * ncol + 1.8, (0.2 * len(pols) + 0.9) * nrow + 0.6))
    axes = fig.subplots(nrow, ncol, squeeze=False, sharey=True)
    y = np.arange(len(pols))
    for k, g in enumerate(groups):
        ax = axes[k // ncol][k % ncol]
        for i, p in enumerate(pols):
            hit = agg.iqm.get((g, p))
            if hit is None:
                continue
            e, n = hit
            c = _LEARNED if p in agg.learned else _CLASSICAL
            ax.plot([e.lo, e.hi], [i, i], color=c, lw=5, alpha=0.45, solid_capstyle="butt")
            ax.plot([e.value], [i], "|", color="k", ms=9, mew=1.5)
        ran = max(agg.iqm[(g, p)][1] for p in pols if (g, p) in agg.iqm)
        ax.set_title(f"{g} ({ran} scenarios)", fontsize=9)
        ax.set_xlim(-0.02, 1.02)
        ax.grid(True, axis="x", alpha=0.3)
        ax.tick_params(labelsize=7)
        if k // ncol == nrow - 1:
            ax.set_xlabel("IQM normalized score", fontsize=8)
    for k in range(len(groups), nrow * ncol):
        axes[k // ncol][k % ncol].axis("off")
    for row in axes:
        row[0].set_yticks(y)
        row[0].set_yticklabels(pols, fontsize=8)
    fig.suptitle(
        "IQM score with 95 % stratified-bootstrap interval (orange: learned, blue: classical)",
        fontsize=10,
    )
    return _save(fig, path)


def plot_profiles(agg: Aggregates, path: str) -> str:
    fig = _figure((8.5, 5.0))
    ax = fig.add_subplot()
    pols = list(reversed(_order(agg)))
    colors = policy_colors(pols)
    for p in pols:
        if p not in agg.profiles:
            continue
        prof, lo, hi = agg.profiles[p]
        ls = "-" if p in agg.learned else "--"
        ax.plot(TAUS, prof, ls, color=colors[p], label=p, lw=1.6)
        ax.fill_between(TAUS, lo, hi, color=colors[p], alpha=0.15)
    ax.set_xlabel("normalized score τ (0: zero torque, 1: the tracking resolution)")
    ax.set_ylabel("fraction of runs with score > τ")
    ax.set_title("Performance profiles over every scenario (dashed: classical; 95 % bands)")
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1.02)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0))
    return _save(fig, path)


def _marks(entries: Sequence[Any]) -> dict[tuple[str, str], str]:
    """``★`` a clear win, ``=`` tied for the top (:func:`nh_envs.bench.protocol.standing`)."""
    by: dict[str, list[Any]] = {}
    for e in entries:
        if e.status == "ok" and e.values:
            by.setdefault(e.scenario, []).append(e)
    out = {}
    for sc, es in by.items():
        st = standing([Cell(e.policy, e.values, e.failed) for e in es])
        for p, (above, tied) in st.items():
            if above == 0:
                out[(sc, p)] = "★" if tied == 0 else "="
    return out


def plot_heatmap(agg: Aggregates, entries: Sequence[Any], path: str) -> str:
    scen = agg.groups["all"]
    pols = list(reversed(_order(agg)))
    grid = np.full((len(scen), len(pols)), np.nan)
    for i, s in enumerate(scen):
        for j, p in enumerate(pols):
            if (s, p) in agg.scores:
                grid[i, j] = stats.iqm(agg.scores[(s, p)])
    fig = _figure((0.62 * len(pols) + 3.2, 0.24 * len(scen) + 1.8))
    ax = fig.add_subplot()
    import matplotlib

    cmap = matplotlib.colormaps["viridis"].with_extremes(bad="#dddddd")
    im = ax.imshow(np.ma.masked_invalid(grid), cmap=cmap, vmin=0, vmax=1, aspect="auto")
    marks = _marks(entries)
    for i, s in enumerate(scen):
        for j, p in enumerate(pols):
            if math.isnan(grid[i, j]):
                continue
            txt = f"{grid[i, j]:.2f}{marks.get((s, p), '')}"
            col = "k" if grid[i, j] > 0.6 else "w"
            ax.text(j, i, txt, ha="center", va="center", fontsize=5.5, color=col)
    ax.set_xticks(np.arange(len(pols)))
    ax.set_xticklabels(pols, rotation=50, ha="right", fontsize=7)
    ax.set_yticks(np.arange(len(scen)))
    ax.set_yticklabels(scen, fontsize=6.5)
    ax.set_title(
        "IQM normalized score per scenario (★ clear win, = tied for the top, grey: n/a)",
        fontsize=9,
    )
    fig.colorbar(im, ax=ax, shrink=0.6, label="score")
    return _save(fig, path)


def plot_aggregates(agg: Aggregates, entries: Sequence[Any], out_dir: str) -> list[str]:
    """The three plots of the module docstring into ``out_dir``."""
    if not agg.scores:
        return []
    f1, f2, f3 = (os.path.join(out_dir, f) for f in PLOT_FILES)
    return [plot_iqm_scores(agg, f1), plot_profiles(agg, f2), plot_heatmap(agg, entries, f3)]
