"""Interval estimates for few-run benchmarks (Agarwal et al. 2021, "Deep RL at the edge of the
statistical precipice"), on numpy only.

The data of one policy is a list of *tasks* (scenarios), each an array of *runs* (one value per
training seed × evaluation episode). Every estimate here follows the formulas of the
authors' ``rliable`` package (v1.2), which ``tests/test_bench_stats.py`` checks against scipy's
reference implementations:

* :func:`iqm`: the interquartile mean, the mean of the middle 50 % of the pooled runs
  (``scipy.stats.trim_mean(x, 0.25)``: ``⌊0.25 n⌋`` values cut from each end; Agarwal et al.
  2021, §4.1);
* :func:`stratified_bootstrap`: resample the runs of every task with replacement,
  independently per task (the task set is fixed: Agarwal et al. 2021, §4 and App. A.1), and
  compute the statistic on each replicate; :func:`interval` turns the replicates into a
  percentile interval (rliable's default method);
* :func:`probability_of_improvement`: ``P(X > Y)`` averaged over tasks, ties counting ½, the
  Mann-Whitney ``U / (n m)`` of each task (Agarwal et al. 2021, §4.3);
* :func:`performance_profile`: the fraction of runs with a score above ``τ``, averaged over
  tasks (the score distribution of Agarwal et al. 2021, §4.2, Eq. 1 with equal task weights).

Higher is better everywhere here (scores); for errors pass ``-error`` or use the scores of
:mod:`nh_envs.bench.protocol`. Seeded, so a run repeats bit for bit on one machine.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

__all__ = [
    "Estimate",
    "iqm",
    "stratified_bootstrap",
    "interval",
    "iqm_estimate",
    "probability_of_improvement",
    "poi_estimate",
    "performance_profile",
    "N_BOOT",
    "CONFIDENCE",
]

#: bootstrap replicates (rliable's examples use 2000-50000; 2000 gives the 2.5 % and 97.5 %
#: quantiles to ≈ ±0.5 % of coverage)
N_BOOT = 2000
#: the interval's coverage
CONFIDENCE = 0.95

Tasks = Sequence[Sequence[float] | np.ndarray]


@dataclass(frozen=True, slots=True)
class Estimate:
    """A point estimate and its bootstrap interval."""

    value: float
    lo: float  # the (1 − confidence)/2 quantile of the replicates
    hi: float  # the (1 + confidence)/2 quantile of the replicates

    def as_tuple(self) -> tuple[float, float, float]:
        return (self.value, self.lo, self.hi)


def _tasks(tasks: Tasks, name: str = "tasks") -> list[np.ndarray]:
    out = [np.asarray(t, dtype=np.float64).ravel() for t in tasks]
    if not out or any(t.size == 0 for t in out):
        raise ValueError(f"{name}: need at least one task, each with at least one run")
    if any(not np.all(np.isfinite(t)) for t in out):
        raise ValueError(f"{name}: values must be finite")
    return out


def iqm(x: np.ndarray | Sequence[float], axis: int = -1) -> np.ndarray | float:
    """The interquartile mean along ``axis`` (scipy's ``trim_mean(x, 0.25)``)."""
    a = np.sort(np.asarray(x, dtype=np.float64), axis=axis)
    n = a.shape[axis]
    if n == 0:
        raise ValueError("iqm of an empty sample")
    cut = int(0.25 * n)
    mid = np.take(a, np.arange(cut, n - cut), axis=axis)
    out = mid.mean(axis=axis)
    return float(out) if np.ndim(out) == 0 else out


def stratified_bootstrap(
    tasks: Tasks,
    statistic: Callable[[np.ndarray], np.ndarray] = iqm,  # type: ignore[assignment]
    *,
    n_boot: int = N_BOOT,
    seed: int = 0,
) -> np.ndarray:
    """``(n_boot,)`` replicates of ``statistic`` on the pooled runs, each task's runs resampled
    with replacement on their own (module docstring). ``statistic`` maps ``(n_boot, N)`` to
    ``(n_boot,)``."""
    ts = _tasks(tasks)
    rng = np.random.default_rng(seed)
    cols = [t[rng.integers(0, t.size, size=(n_boot, t.size))] for t in ts]
    return np.asarray(statistic(np.concatenate(cols, axis=1)), dtype=np.float64)


def interval(point: float, replicates: np.ndarray, confidence: float = CONFIDENCE) -> Estimate:
    """The percentile interval of ``replicates`` around ``point``."""
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must be in (0, 1), got {confidence!r}")
    lo, hi = np.quantile(replicates, [(1 - confidence) / 2, (1 + confidence) / 2])
    return Estimate(float(point), float(lo), float(hi))


def iqm_estimate(tasks: Tasks, *, n_boot: int = N_BOOT, seed: int = 0) -> Estimate:
    """The IQM of the pooled runs with its stratified-bootstrap interval."""
    ts = _tasks(tasks)
    point = iqm(np.concatenate(ts))
    return interval(float(point), stratified_bootstrap(ts, n_boot=n_boot, seed=seed))


def _poi(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """``P(X > Y) + ½ P(X = Y)`` along the last axis of ``x (…, n)`` and ``y (…, m)``."""
    gt = (x[..., :, None] > y[..., None, :]).mean(axis=(-2, -1))
    eq = (x[..., :, None] == y[..., None, :]).mean(axis=(-2, -1))
    return gt + 0.5 * eq


def probability_of_improvement(x_tasks: Tasks, y_tasks: Tasks) -> float:
    """``P(X > Y)``: per task the probability that a run of X beats a run of Y (ties ½),
    averaged over the tasks (both lists in the same task order)."""
    xs, ys = _tasks(x_tasks, "x_tasks"), _tasks(y_tasks, "y_tasks")
    if len(xs) != len(ys):
        raise ValueError(f"x_tasks has {len(xs)} tasks, y_tasks {len(ys)}: same tasks needed")
    return float(np.mean([_poi(x, y) for x, y in zip(xs, ys)]))


def poi_estimate(
    x_tasks: Tasks, y_tasks: Tasks, *, n_boot: int = N_BOOT, seed: int = 0
) -> Estimate:
    """:func:`probability_of_improvement` with its stratified-bootstrap interval (the runs of
    X and of Y resampled independently within each task)."""
    xs, ys = _tasks(x_tasks, "x_tasks"), _tasks(y_tasks, "y_tasks")
    point = probability_of_improvement(xs, ys)
    rng = np.random.default_rng(seed)
    reps = np.zeros(n_boot)
    for x, y in zip(xs, ys):
        bx = x[rng.integers(0, x.size, size=(n_boot, x.size))]
        by = y[rng.integers(0, y.size, size=(n_boot, y.size))]
        reps += _poi(bx, by)
    return interval(point, reps / len(xs))


def performance_profile(
    tasks: Tasks, taus: np.ndarray | Sequence[float], *, n_boot: int = N_BOOT, seed: int = 0
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The fraction of runs with a score ``> τ`` (per task, then averaged) at each ``τ``, and
    its stratified-bootstrap interval: ``(profile, lo, hi)``, each ``(len(taus),)``."""
    ts = _tasks(tasks)
    tau = np.asarray(taus, dtype=np.float64)
    point = np.mean([(t[:, None] > tau).mean(axis=0) for t in ts], axis=0)
    rng = np.random.default_rng(seed)
    reps = np.zeros((n_boot, tau.size))
    for t in ts:
        b = t[rng.integers(0, t.size, size=(n_boot, t.size))]
        reps += (b[:, :, None] > tau).mean(axis=1)
    reps /= len(ts)
    lo, hi = np.quantile(reps, [(1 - CONFIDENCE) / 2, (1 + CONFIDENCE) / 2], axis=0)
    return point, lo, hi
