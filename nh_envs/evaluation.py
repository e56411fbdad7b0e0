"""Policy-agnostic evaluation: rollouts, time series and the metrics of :mod:`nh_envs.metrics`.

``evaluate(policy, env_id, env_kwargs, episodes, seed, n_jobs)`` runs any policy that follows
SB3's ``predict`` protocol (a baseline, an agent, an SB3 model, a name or a path: see
:mod:`nh_envs.policies`) on ``gym.make(env_id, **env_kwargs)`` built in the observation mode the
policy declares, and returns per-episode metrics and time series. Every policy goes through
the same loop:

1. build the env (``observation=policy.observation_mode``), check the policy's ``tasks``;
2. build a fresh policy for it (``spec.build(env)``; a not-applicable error -> status
   ``"not_applicable"``), apply ``policy.wrap_env(env)`` if the policy has one;
3. ``reset(seed=seed + i)``, then ``predict`` on the batched observation ``(1, d)`` with
   ``episode_start`` true on the first step, until termination or truncation;
4. record the true pose (plant state), the reference, the errors (``info["position_error"]``,
   ``info["heading_error"]``), the true velocity and slip (``plant.observe_scalar``), the
   applied torque (``info["measurement"]["torque"]``) and the policy's own compute time.

An episode that terminates early (the env terminates, or the policy returns a non-finite
action) is ``failed`` and keeps its metrics. Episode ``i`` uses seed
``seed + i``; the policy is rebuilt per episode, so ``n_jobs > 1`` (processes) gives exactly
the numbers of ``n_jobs = 1`` (``step_cost_us`` aside, which is a wall-clock measurement).
"""

from __future__ import annotations

import concurrent.futures as cf
import math
import multiprocessing
import time as _time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np

from . import metrics as _m
from .policies import PolicySpec, not_applicable_errors, resolve_policy
from .suites import EVAL_SEED_BASE

__all__ = [
    "EpisodeResult",
    "EvalResult",
    "Job",
    "evaluate",
    "iter_jobs",
    "make_env",
    "run_episode",
    "run_jobs",
    "SERIES_KEYS",
    "STATUSES",
]

#: the time series of an episode (``K + 1`` rows; ``torque[0]`` is zero, before any step)
SERIES_KEYS: tuple[str, ...] = (
    "time",  # (K+1,) [s]
    "pose",  # (K+1, 3) true (x, y, θ) of the axle midpoint [m, m, rad]
    "reference",  # (K+1, 3) reference pose (x_r, y_r, θ_r) (path: closest point; parking: target)
    "pos_err",  # (K+1,) the env's position_error [m]
    "heading_err",  # (K+1,) the env's heading_error [rad]
    "velocity",  # (K+1, 2) true (v, ω)
    "ref_velocity",  # (K+1, 2) (v_r, ω_r)
    "torque",  # (K+1, 2) applied (τR, τL) [N m]
    "slip",  # (K+1, 3) (slip_w, slip_R, slip_L) [m/s]
)
#: ok: ran to the end; failed: terminated early; not_applicable: the policy cannot run it;
#: error: the policy raised (a bug, reported, never hidden)
STATUSES = ("ok", "failed", "not_applicable", "error")


@dataclass
class EpisodeResult:
    """One episode: its identity, status, metrics and (optionally) time series."""

    scenario: str
    policy: str
    seed: int
    status: str
    metrics: dict[str, float] = field(default_factory=dict)
    series: dict[str, np.ndarray] | None = None
    reason: str = ""  # why it failed / is not applicable / raised
    steps: int = 0

    @property
    def applicable(self) -> bool:
        return self.status in ("ok", "failed")

    def row(self) -> dict[str, Any]:
        """A flat dict (scenario, policy, seed, status, steps, every metric, reason)."""
        out: dict[str, Any] = {
            "scenario": self.scenario,
            "policy": self.policy,
            "seed": self.seed,
            "status": self.status,
            "steps": self.steps,
        }
        for k in _m.METRICS:
            out[k] = self.metrics.get(k, math.nan)
        out["reason"] = self.reason
        return out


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


@dataclass(frozen=True)
class Job:
    """One episode to run: a picklable unit of work for a worker process."""

    scenario: str
    spec: PolicySpec
    env_id: str
    env_kwargs: tuple[tuple[str, Any], ...]
    seed: int
    keep_series: bool = True


def make_env(
    env_id: str, env_kwargs: Mapping[str, Any] | None, observation_mode: str, **extra: Any
) -> gym.Env:
    """``gym.make(env_id, **env_kwargs)`` in ``observation_mode`` with clear errors.

    An unknown id raises ``ValueError`` listing the registered ids; ``env_kwargs`` that set a
    different ``observation`` than the policy reads raise ``ValueError``; unknown kwargs raise
    the env's ``TypeError`` naming them.
    """
    import nh_envs  # noqa: F401  (registers the ids)

    kw = dict(env_kwargs or {})
    if "observation" in kw and kw["observation"] != observation_mode:
        raise ValueError(
            f"env_kwargs set observation={kw['observation']!r}, but the policy reads the "
            f"{observation_mode!r} observation; drop 'observation' from env_kwargs"
        )
    kw["observation"] = observation_mode
    kw.update(extra)
    if env_id not in gym.registry:
        known = sorted(k for k in gym.registry if k.startswith("nh_envs/"))
        raise ValueError(f"unknown env id {env_id!r}; registered nh_envs ids: {known}")
    return gym.make(env_id, disable_env_checker=True, **kw)


class _Recorder:
    """Collects the time series of one episode from the env's info and the plant's truth."""

    def __init__(self, base: Any) -> None:
        self.base = base
        self.rows: dict[str, list[Any]] = {k: [] for k in SERIES_KEYS}

    def add(self, info: Mapping[str, Any]) -> None:
        b = self.base
        meas = info["measurement"]
        s = b.state
        truth = b.plant.observe_scalar(s, b.true_robot)
        ref = meas["reference"]
        r = self.rows
        r["time"].append(float(meas["time"]))
        r["pose"].append((s[0], s[1], s[2]))
        r["reference"].append(tuple(ref["pose"]))
        r["pos_err"].append(float(info["position_error"]))
        r["heading_err"].append(float(info["heading_error"]))
        r["velocity"].append((truth[0], truth[1]))
        r["ref_velocity"].append(tuple(ref["velocity"]))
        r["torque"].append(tuple(meas["torque"]))
        r["slip"].append((truth[4], truth[5], truth[6]))

    def arrays(self) -> dict[str, np.ndarray]:
        return {k: np.asarray(v, dtype=float) for k, v in self.rows.items()}


def _not_applicable(job: Job, reason: str) -> EpisodeResult:
    return EpisodeResult(job.scenario, job.spec.name, job.seed, "not_applicable", reason=reason)


def run_episode(
    job: Job,
    *,
    render_mode: str | None = None,
    on_step: Callable[[Any], Any] | None = None,
) -> EpisodeResult:
    """Run one episode of ``job`` (see the module docstring).

    ``render_mode`` builds the env with that render mode and ``on_step(env)`` is called after
    the reset and after every step (``nh-envs play`` collects frames with it).
    """
    spec = job.spec
    extra = {} if render_mode is None else {"render_mode": render_mode}
    env = make_env(job.env_id, dict(job.env_kwargs), spec.observation_mode, **extra)
    try:
        base: Any = env.unwrapped
        task = base.config.task
        if not spec.applicable(task):
            return _not_applicable(
                job, f"{spec.name} runs the task(s) {list(spec.tasks or ())}, not {task!r}"
            )
        try:
            policy = spec.build(env)
        except not_applicable_errors() as exc:
            return _not_applicable(job, str(exc))
        wrap = getattr(policy, "wrap_env", None)
        if callable(wrap):
            env = wrap(env)
        return _rollout(job, env, base, policy, on_step)
    finally:
        env.close()


def _rollout(
    job: Job, env: Any, base: Any, policy: Any, on_step: Callable[[Any], Any] | None
) -> EpisodeResult:
    obs, info = env.reset(seed=job.seed)
    rec = _Recorder(base)
    rec.add(info)
    if on_step is not None:
        on_step(env)
    start = np.ones(1, dtype=bool)
    not_start = np.zeros(1, dtype=bool)
    state: Any = None
    cost_ns = 0
    steps = 0
    terminated = truncated = False
    reason = ""
    predict = policy.predict
    clock = _time.perf_counter_ns
    while not (terminated or truncated):
        batch = np.asarray(obs)[None, :]
        t0 = clock()
        action, state = predict(batch, state=state, episode_start=start, deterministic=True)
        cost_ns += clock() - t0
        start = not_start
        action = np.asarray(action, dtype=np.float32).reshape(-1)
        if not np.all(np.isfinite(action)):  # the policy diverged: the episode ends, failed
            terminated = True
            reason = f"the policy returned a non-finite action {action.tolist()}"
            break
        obs, _, terminated, truncated, info = env.step(action)
        steps += 1
        if info.get("numerical_failure"):
            reason = "numerical failure of the plant"
            break
        rec.add(info)
        if on_step is not None:
            on_step(env)
        if terminated:
            if info.get("collision"):
                reason = "collision"
            else:
                reason = (
                    f"lost the reference (position error {info['position_error']:.3g} m > "
                    f"max_error {base.task.max_error:g} m)"
                )
    failed = bool(terminated)
    series = rec.arrays()
    mets = _m.episode_metrics(
        series,
        torque_limit=base.true_robot.torque_limit,
        failed=failed,
        step_cost_us=cost_ns / 1000.0 / max(steps, 1),
    )
    return EpisodeResult(
        job.scenario,
        job.spec.name,
        job.seed,
        "failed" if failed else "ok",
        mets,
        series if job.keep_series else None,
        reason,
        steps,
    )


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
    if errors not in ("raise", "record"):
        raise ValueError(f"errors must be 'raise' or 'record', got {errors!r}")
    if not isinstance(n_jobs, int) or isinstance(n_jobs, bool) or n_jobs < 1:
        raise ValueError(f"n_jobs must be an integer >= 1, got {n_jobs!r}")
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

    The default seed is :data:`nh_envs.suites.EVAL_SEED_BASE` (1000): seeds below it are for
    tuning and training.

    ``policy``: a :class:`~nh_envs.policies.PolicySpec`, a baseline or shipped agent name, a
    path to an agent, or any object with SB3's ``predict`` (its ``observation_mode`` attribute
    says which observation it reads; default ``"task"``). Returns an :class:`EvalResult`: one
    :class:`EpisodeResult` per episode with every metric of :data:`nh_envs.metrics.METRICS`
    and, with ``keep_series``, the time series of :data:`SERIES_KEYS`. A policy that cannot run
    the env gives episodes with status ``"not_applicable"``.
    """
    if isinstance(episodes, bool) or not isinstance(episodes, int) or episodes < 1:
        raise ValueError(f"episodes must be an integer >= 1, got {episodes!r}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
        raise ValueError(f"seed must be an integer, got {seed!r}")
    spec = resolve_policy(policy)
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
    scenarios: Iterable[Any], specs: Sequence[PolicySpec], keep_series: str = "first"
) -> list[Job]:
    """Jobs for every (scenario, policy, seed), in that order; ``keep_series`` is ``"all"``,
    ``"first"`` (the first seed of each scenario, for plots) or ``"none"``."""
    if keep_series not in ("all", "first", "none"):
        raise ValueError(f"keep_series must be all, first or none, got {keep_series!r}")
    jobs = []
    for sc in scenarios:
        for spec in specs:
            for k, s in enumerate(sc.seeds):
                keep = keep_series == "all" or (keep_series == "first" and k == 0)
                jobs.append(Job(sc.name, spec, sc.env_id, _freeze(sc.env_kwargs), int(s), keep))
    return jobs
