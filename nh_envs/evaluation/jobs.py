"""Many episodes: :func:`evaluate` (one policy on one env), :func:`run_jobs` (serial or in
processes) and :func:`iter_jobs` (every scenario x policy x seed of a suite).

``evaluate(policy, env_id, env_kwargs, episodes, seed, n_jobs)`` runs a policy factory or any
object with SB3's ``predict`` (see :mod:`nh_envs.evaluation.policy`) and returns per-episode
metrics and time series. Episode ``i`` uses seed ``seed + i``; the policy is rebuilt per
episode, so ``n_jobs > 1`` (processes) gives exactly the numbers of ``n_jobs = 1``
(``step_cost_us`` aside, which is a wall-clock measurement). Names of installed policies
(``"backstepping"``, a shipped agent, a path) are resolved by the bench layer:
``nh_envs.bench.evaluate`` takes them.
"""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from ..validation import choice, integer
from . import metrics as _m
from .policy import as_factory
from .rollout import EpisodeResult, Job, make_env, run_episode

__all__ = ["EVAL_SEED_BASE", "EvalResult", "evaluate", "iter_jobs", "run_jobs"]

#: evaluation seeds start here; tuning and training use seeds below it
EVAL_SEED_BASE = 1000


@dataclass
class EvalResult:
    """What :func:`evaluate` returns: the episodes of one policy on one env."""

    policy: str
    env_id: str
    env_kwargs: dict[str, Any]
    episodes: list[EpisodeResult]

    @property
    def applicable(self) -> bool:
        return any(e.applicable for e in self.episodes)

    def metrics(self) -> list[dict[str, float]]:
        """Per-episode metrics (applicable episodes, in seed order)."""
        return [dict(e.metrics) for e in self.episodes if e.applicable]

    def summary(self, seed: int = 0) -> dict[str, tuple[float, float, float]]:
        """Per metric: ``(mean, lo, hi)`` with a 95 % bootstrap interval over the episodes."""
        rows = self.metrics()
        return {k: _m.bootstrap_ci([r[k] for r in rows], seed=seed) for k in _m.METRICS}

    def rows(self) -> list[dict[str, Any]]:
        return [e.row() for e in self.episodes]


def _run_recorded(job: Job) -> EpisodeResult:
    try:
        return run_episode(job)
    except Exception as exc:  # a policy or env bug: reported in the results, never dropped
        return EpisodeResult(
            job.scenario, job.spec.name, job.seed, "error", reason=f"{type(exc).__name__}: {exc}"
        )


def _init_worker() -> None:
    import nh_envs  # noqa: F401  (registers the ids in the worker)


def run_jobs(
    jobs: Sequence[Job],
    n_jobs: int = 1,
    *,
    errors: str = "raise",
    progress: Callable[[int], Any] | None = None,
) -> list[EpisodeResult]:
    """Run ``jobs`` serially (``n_jobs=1``) or in ``n_jobs`` processes; results in job order.

    ``errors="raise"`` re-raises a policy's exception; ``"record"`` returns it as an episode with
    status ``"error"``. ``progress(n)`` is called after each finished episode.
    """
    choice("errors", errors, ("raise", "record"))
    n_jobs = integer("n_jobs", n_jobs, lo=1)
    fn = run_episode if errors == "raise" else _run_recorded
    out: list[EpisodeResult | None] = [None] * len(jobs)
    if n_jobs == 1 or len(jobs) <= 1:
        for i, job in enumerate(jobs):
            out[i] = fn(job)
            if progress is not None:
                progress(1)
    else:
        ctx = multiprocessing.get_context("spawn")  # no fork of a process holding torch threads
        with cf.ProcessPoolExecutor(
            max_workers=min(n_jobs, len(jobs)), mp_context=ctx, initializer=_init_worker
        ) as pool:
            futures = {pool.submit(fn, job): i for i, job in enumerate(jobs)}
            for fut in cf.as_completed(futures):
                out[futures[fut]] = fut.result()
                if progress is not None:
                    progress(1)
    return [r for r in out if r is not None]


def _freeze(kwargs: Mapping[str, Any] | None) -> tuple[tuple[str, Any], ...]:
    return tuple(sorted(dict(kwargs or {}).items()))


def evaluate(
    policy: Any,
    env_id: str,
    env_kwargs: Mapping[str, Any] | None = None,
    episodes: int = 10,
    seed: int = EVAL_SEED_BASE,
    n_jobs: int = 1,
    *,
    keep_series: bool = True,
    scenario: str = "",
    errors: str = "raise",
    progress: bool | Callable[[int], Any] = False,
) -> EvalResult:
    """Evaluate ``policy`` on ``episodes`` episodes of ``env_id`` seeded ``seed, seed + 1, ...``.

    The default seed is :data:`EVAL_SEED_BASE` (1000): seeds below it are for tuning and
    training.

    ``policy``: a policy factory (:mod:`nh_envs.evaluation.policy`) or any object with SB3's
    ``predict`` (its ``observation_mode`` attribute says which observation it reads; default
    ``"task"``); a name raises ``TypeError`` (``nh_envs.bench.evaluate`` resolves names).
    Returns an :class:`EvalResult`: one :class:`EpisodeResult` per episode with every metric of
    :data:`nh_envs.evaluation.metrics.METRICS` and, with ``keep_series``, the time series of
    :data:`~nh_envs.evaluation.rollout.SERIES_KEYS`. A policy that cannot run the env gives
    episodes with status ``"not_applicable"``.
    """
    episodes = integer("episodes", episodes, lo=1)
    seed = integer("seed", seed)
    spec = as_factory(policy)
    kw = _freeze(env_kwargs)
    # build once here, so a bad id or kwarg raises in the caller's process with its message
    make_env(env_id, dict(kw), spec.observation_mode).close()
    jobs = [
        Job(scenario or env_id, spec, env_id, kw, int(seed) + i, keep_series)
        for i in range(episodes)
    ]
    bar = _progress_callback(progress, len(jobs), f"eval {spec.name}")
    try:
        eps = run_jobs(jobs, n_jobs, errors=errors, progress=bar)
    finally:
        _close_bar(bar)
    return EvalResult(spec.name, env_id, dict(kw), eps)


def _progress_callback(
    progress: bool | Callable[[int], Any] | None, total: int, desc: str
) -> Callable[[int], Any] | None:
    if callable(progress):
        return progress
    if not progress:
        return None
    from tqdm.auto import tqdm

    bar = tqdm(total=total, desc=desc, unit="ep")
    return bar.update


def _close_bar(cb: Callable[[int], Any] | None) -> None:
    owner = getattr(cb, "__self__", None)
    if owner is not None and hasattr(owner, "close"):
        owner.close()


def iter_jobs(
    scenarios: Iterable[Any], specs: Sequence[Any], keep_series: str = "first"
) -> list[Job]:
    """Jobs for every (scenario, policy, seed), in that order; ``keep_series`` is ``"all"``,
    ``"first"`` (the first seed of each scenario, for plots) or ``"none"``.

    A scenario is anything with ``name``, ``env_id``, ``env_kwargs`` and ``seeds`` (the bench
    layer's ``Scenario``); ``specs`` are policy factories."""
    choice("keep_series", keep_series, ("all", "first", "none"))
    jobs = []
    for sc in scenarios:
        for spec in specs:
            for k, s in enumerate(sc.seeds):
                keep = keep_series == "all" or (keep_series == "first" and k == 0)
                jobs.append(Job(sc.name, spec, sc.env_id, _freeze(sc.env_kwargs), int(s), keep))
    return jobs
