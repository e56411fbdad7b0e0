"""Policy-agnostic evaluation: rollouts, time series and the metrics of docs/benchmarks.md.

* :mod:`~nh_envs.evaluation.policy`: what the evaluator runs, a policy factory (``name``,
  ``observation_mode``, ``tasks``, ``build(env)``) or an object with SB3's ``predict``;
* :mod:`~nh_envs.evaluation.rollout`: one episode (:class:`Job` -> :class:`EpisodeResult`);
* :mod:`~nh_envs.evaluation.jobs`: :func:`evaluate`, :func:`run_jobs` (serial or in
  processes), :func:`iter_jobs`;
* :mod:`~nh_envs.evaluation.metrics`: the metrics, pure functions on the time series.

This package knows no policy by name (numpy and gymnasium only): ``nh_envs.bench`` finds the
installed policies (baselines, agents, third-party packages) and resolves names.
"""

from __future__ import annotations

from ..errors import NotApplicableError
from . import metrics
from .jobs import EVAL_SEED_BASE, EvalResult, evaluate, iter_jobs, run_jobs
from .policy import OBSERVATION_MODES, ObjectPolicy, PolicyFactory, as_factory
from .rollout import SERIES_KEYS, EpisodeResult, Job, make_env, run_episode

__all__ = [
    "EVAL_SEED_BASE",
    "OBSERVATION_MODES",
    "SERIES_KEYS",
    "EpisodeResult",
    "EvalResult",
    "Job",
    "NotApplicableError",
    "ObjectPolicy",
    "PolicyFactory",
    "as_factory",
    "evaluate",
    "iter_jobs",
    "make_env",
    "metrics",
    "run_episode",
    "run_jobs",
]
