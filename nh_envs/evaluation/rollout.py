"""One episode of a policy on an env: the rollout loop and its time series.

:func:`run_episode` runs a :class:`Job` (a policy factory, see
:mod:`nh_envs.evaluation.policy`, on one seed of ``gym.make(env_id, **env_kwargs)``). Every
policy goes through the same loop:

1. build the env (``observation=policy.observation_mode``), check the policy's ``tasks``;
2. build a fresh policy for it (``factory.build(env)``; a
   :class:`~nh_envs.errors.NotApplicableError` -> status ``"not_applicable"``), apply
   ``policy.wrap_env(env)`` if the built policy has one;
3. ``reset(seed=seed)``, then ``predict`` on the batched observation ``(1, d)`` with
   ``episode_start`` true on the first step, until termination or truncation;
4. record the true pose (plant state), the reference, the errors (``info["position_error"]``,
   ``info["heading_error"]``), the true velocity and slip (``plant.observe_scalar``), the
   applied torque (``info["measurement"]["torque"]``) and the policy's own compute time.

An episode that terminates early (the env terminates, or the policy returns a non-finite
action) is ``failed`` and keeps its metrics (:mod:`nh_envs.evaluation.metrics`).
"""

from __future__ import annotations

import math
import time as _time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np

from ..errors import NotApplicableError
from . import metrics as _m
from .policy import applicable

__all__ = ["EpisodeResult", "Job", "make_env", "run_episode", "SERIES_KEYS"]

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


@dataclass
class EpisodeResult:
    """One episode: its identity, status, metrics and (optionally) time series.

    ``status``: ``"ok"`` (ran to the end), ``"failed"`` (terminated early),
    ``"not_applicable"`` (the policy cannot run it) or ``"error"`` (the policy raised: a bug,
    reported, never hidden).
    """

    scenario: str
    policy: str
    seed: int
    status: str
    metrics: dict[str, float] = field(default_factory=dict)
    series: dict[str, np.ndarray] | None = None
    reason: str = ""  # why it failed / is not applicable / raised
    steps: int = 0
    training_seed: int | None = None  # a learned policy's training seed (None: not one)

    @property
    def applicable(self) -> bool:
        return self.status in ("ok", "failed")

    def row(self) -> dict[str, Any]:
        """A flat dict (scenario, policy, seed, status, steps, every metric, reason)."""
        out: dict[str, Any] = {
            "scenario": self.scenario,
            "policy": self.policy,
            "seed": self.seed,
            "training_seed": self.training_seed,
            "status": self.status,
            "steps": self.steps,
        }
        for k in _m.METRICS:
            out[k] = self.metrics.get(k, math.nan)
        out["reason"] = self.reason
        return out


@dataclass(frozen=True)
class Job:
    """One episode to run: a picklable unit of work for a worker process."""

    scenario: str
    spec: Any  # the policy factory (nh_envs.evaluation.policy), pickled to a worker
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
        if not applicable(spec, task):
            return _not_applicable(
                job, f"{spec.name} runs the task(s) {list(spec.tasks or ())}, not {task!r}"
            )
        try:
            policy = spec.build(env)
        except NotApplicableError as exc:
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
