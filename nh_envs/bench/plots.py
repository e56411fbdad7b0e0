"""Leaderboard plots (PNG): trajectories over the reference, error against time, torques, and a
grouped bar chart of ``rmse_pos`` per scenario and policy.

matplotlib is imported here only, through its object-oriented API on the Agg canvas (no
pyplot, no change of the user's backend); without it an ImportError names
``pip install 'nh-envs[plots]'``. Each scenario plots the first seed's episode of every policy.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

__all__ = [
    "plot_trajectories",
    "plot_errors",
    "plot_torques",
    "plot_bars",
    "plot_bench",
    "policy_colors",
]

_HINT = "pip install 'nh-envs[plots]'"

#: one scenario's recorded series by policy name (each an ``EpisodeResult.series``)
Series = Mapping[str, Mapping[str, np.ndarray]]
#: a colour per policy name (:func:`policy_colors`); None: :func:`policy_colors` of the series
Colors = Mapping[str, Any] | None


def _mpl() -> tuple[Any, Any]:
    try:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
    except ImportError as exc:
        raise ImportError(f"plots need matplotlib; install it with: {_HINT}") from exc
    return Figure, FigureCanvasAgg


def _figure(size: tuple[float, float]) -> Any:
    Figure, Canvas = _mpl()
    fig = Figure(figsize=size, dpi=100, layout="constrained")
    Canvas(fig)
    return fig


def _save(fig: Any, path: str) -> str:
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    fig.savefig(path)
    return path


def policy_colors(policies: Sequence[str]) -> dict[str, Any]:
    """A fixed colour per policy (tab10, then tab20), in the given order."""
    import matplotlib

    cmap = matplotlib.colormaps["tab10" if len(policies) <= 10 else "tab20"]
    return {p: cmap(i % cmap.N) for i, p in enumerate(policies)}


def _thin(n: int, max_points: int = 4000) -> slice:
    return slice(None, None, max(1, int(math.ceil(n / max_points))))


def plot_trajectories(title: str, series: Series, path: str, colors: Colors = None) -> str:
    """x-y paths of every policy over the reference (dashed black; parking: the target ★)."""
    fig = _figure((6.4, 5.6))
    ax = fig.add_subplot()
    colors = colors or policy_colors(list(series))
    first = next(iter(series.values()))
    ref = first["reference"]
    if np.ptp(ref[:, 0]) + np.ptp(ref[:, 1]) < 1e-9:
        ax.plot(ref[0, 0], ref[0, 1], "k*", ms=14, label="target")
    else:
        sl = _thin(len(ref))
        ax.plot(ref[sl, 0], ref[sl, 1], "k--", lw=1.2, label="reference")
    for name, s in series.items():
        p = s["pose"]
        sl = _thin(len(p))
        ax.plot(p[sl, 0], p[sl, 1], color=colors[name], lw=1.3, label=name)
        ax.plot(p[0, 0], p[0, 1], "o", color=colors[name], ms=4)
        ax.plot(p[-1, 0], p[-1, 1], "s", color=colors[name], ms=4)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(f"{title}: trajectories (o start, □ end)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, loc="best")
    return _save(fig, path)


def _plot_pair(
    title: str,
    series: Series,
    path: str,
    colors: Colors,
    rows: Callable[[Mapping[str, np.ndarray]], tuple[np.ndarray, np.ndarray, np.ndarray]],
    ylabels: tuple[str, str],
    what: str,
    *,
    lw: float,
    log_top: bool = False,
) -> str:
    """Two panels against time, one line per policy: ``rows(s)`` gives ``(t, top, bottom)``
    of a policy's series ``s``; the top panel on a log scale where ``log_top``."""
    fig = _figure((7.5, 5.2))
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    colors = colors or policy_colors(list(series))
    top = ax1.semilogy if log_top else ax1.plot
    for name, s in series.items():
        t, y1, y2 = rows(s)
        sl = _thin(len(t))
        top(t[sl], y1[sl], color=colors[name], lw=lw, label=name)
        ax2.plot(t[sl], y2[sl], color=colors[name], lw=lw)
    ax1.set_ylabel(ylabels[0])
    ax2.set_ylabel(ylabels[1])
    ax2.set_xlabel("t [s]")
    ax1.set_title(f"{title}: {what}")
    for ax in (ax1, ax2):
        ax.grid(True, alpha=0.3)
    ax1.legend(fontsize=7, loc="best")
    return _save(fig, path)


def plot_errors(title: str, series: Series, path: str, colors: Colors = None) -> str:
    """Position error (log scale) and heading error against time."""

    def rows(s: Mapping[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return s["time"], np.maximum(s["pos_err"], 1e-9), s["heading_err"]

    labels = ("position error [m]", "heading error [rad]")
    return _plot_pair(
        title, series, path, colors, rows, labels, "error against time", lw=1.1, log_top=True
    )


def plot_torques(title: str, series: Series, path: str, colors: Colors = None) -> str:
    """Applied wheel torques τR, τL against time."""

    def rows(s: Mapping[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        tau = s["torque"][1:]
        return s["time"][1:], tau[:, 0], tau[:, 1]

    return _plot_pair(
        title, series, path, colors, rows, ("τ_R [N m]", "τ_L [N m]"), "wheel torques", lw=0.9
    )


def plot_bars(
    entries: Sequence[Any],
    scenarios: Sequence[str],
    policies: Sequence[str],
    path: str,
    metric: str = "rmse_pos",
    colors: Mapping[str, Any] | None = None,
) -> str:
    """Grouped bars of ``metric`` (mean, 95 % interval as error bars; log scale) per scenario
    and policy, centred on the scenario; a policy without a bar did not run it (n/a, error)."""
    cell = {(e.scenario, e.policy): e for e in entries}
    n_s = len(scenarios)
    fig = _figure((max(8.0, 0.45 * n_s + 2.0), 5.0))
    ax = fig.add_subplot()
    colors = colors or policy_colors(list(policies))
    x = np.arange(n_s)
    labelled: set[str] = set()
    for i, sc in enumerate(scenarios):
        cells = []
        for pol in policies:
            e = cell.get((sc, pol))
            st = e.stats.get(metric) if e is not None and e.status == "ok" else None
            if st is not None and math.isfinite(st[0]) and st[0] > 0:
                cells.append((pol, st))
        width = 0.8 / max(len(cells), 1)
        for j, (pol, (mean, lo, hi)) in enumerate(cells):  # centred on the scenario's tick
            ax.bar(
                i + (j - (len(cells) - 1) / 2) * width,
                mean,
                width,
                yerr=[[max(mean - lo, 0.0)], [max(hi - mean, 0.0)]],
                capsize=1.5,
                color=colors[pol],
                label=None if pol in labelled else pol,
                error_kw={"lw": 0.6},
            )
            labelled.add(pol)
    ax.set_yscale("log")
    ax.set_xticks(x)
    ax.set_xticklabels(scenarios, rotation=60, ha="right", fontsize=7)
    ax.set_ylabel(f"{metric} [m]")
    ax.set_title(f"{metric} per scenario and policy (mean over the seeds, 95 % interval)")
    ax.grid(True, axis="y", alpha=0.3)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0))  # outside, right
    return _save(fig, path)


def _plot_scenario(
    name: str, series: Mapping[str, Any], base: str, colors: Mapping[str, Any]
) -> list[str]:
    return [
        plot_trajectories(name, series, f"{base}_trajectory.png", colors),
        plot_errors(name, series, f"{base}_error.png", colors),
        plot_torques(name, series, f"{base}_torque.png", colors),
    ]


def plot_bench(
    res: Any, out_dir: str, *, n_jobs: int = 1, progress: Callable[[int], Any] | None = None
) -> list[str]:
    """Every plot of a :class:`~nh_envs.bench.leaderboard.BenchResult` into ``out_dir``.

    Per scenario ``<name>_trajectory.png``, ``<name>_error.png``, ``<name>_torque.png`` (the
    first seed's episode of each policy that ran it), then ``rmse_pos.png`` and
    ``rmse_pos_ss.png`` (the headline metric); ``n_jobs``
    processes draw the scenarios.
    """
    _mpl()
    names = [p.name for p in res.policies]
    colors = policy_colors(names)
    by: dict[str, dict[str, Any]] = {}
    for ep in res.episodes:
        if ep.series is not None and ep.applicable:
            by.setdefault(ep.scenario, {}).setdefault(ep.policy, ep.series)
    work = []
    for sc in res.scenarios:
        series = {p: by[sc.name][p] for p in names if p in by.get(sc.name, {})}
        work.append((sc.name, series, os.path.join(out_dir, sc.name), colors))
    done: dict[str, list[str]] = {}
    if n_jobs > 1 and len(work) > 1:
        import concurrent.futures as cf
        import multiprocessing

        ctx = multiprocessing.get_context("spawn")
        with cf.ProcessPoolExecutor(max_workers=min(n_jobs, len(work)), mp_context=ctx) as pool:
            futs = {pool.submit(_plot_scenario, *w): w[0] for w in work if w[1]}
            for fut in cf.as_completed(futs):
                done[futs[fut]] = fut.result()
                if progress is not None:
                    progress(1)
    else:
        for w in work:
            if w[1]:
                done[w[0]] = _plot_scenario(*w)
                if progress is not None:
                    progress(1)
    paths = [p for w in work for p in done.get(w[0], [])]
    for metric in ("rmse_pos", "rmse_pos_ss"):  # the spec's chart and the headline metric
        paths.append(
            plot_bars(
                res.entries,
                [sc.name for sc in res.scenarios],
                names,
                os.path.join(out_dir, f"{metric}.png"),
                metric=metric,
                colors=colors,
            )
        )
    return paths
