"""The weak reference of the normalized score: zero torque (:mod:`nh_envs.bench.protocol`).

:class:`ZeroTorque` is a policy factory whose policy always applies zero torque: the robot is
left to its initial velocity, friction and disturbances. The bench runs it on every scenario
and seed beside the policies (its episodes are in ``episodes.jsonl``, never in the tables), and
its IQM ``rmse_pos_ss`` per scenario is the error that scores 0, except on the path-following
rows, where the robot left alone stays on the path at its start: there the error that scores 0
is the row's lost bound (:func:`lost_bound`; :mod:`nh_envs.bench.protocol`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np

from ..evaluation import EpisodeResult
from ..evaluation import metrics as _m
from . import stats
from .protocol import REFERENCE_POLICY
from .suites import Scenario

__all__ = ["ZeroTorque", "reference_errors", "lost_bound", "PATH_TASK"]

#: the task whose weak reference is its lost bound, not the zero-torque error
PATH_TASK = "path_following"


class _Zero:
    observation_mode = "task"
    tasks = None

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        n = int(np.shape(observation)[0]) if np.ndim(observation) > 1 else 1
        return np.zeros((n, 2), dtype=np.float32), state


@dataclass(frozen=True)
class ZeroTorque:
    """The factory of the zero-torque policy (module docstring)."""

    name: str = REFERENCE_POLICY
    observation_mode: str = "task"
    tasks: tuple[str, ...] | None = None
    kind = "reference"

    def build(self, env: Any) -> _Zero:
        return _Zero()


def lost_bound(scenario: Scenario) -> tuple[str, float]:
    """The task of a scenario's env and its lost bound ``max_error`` [m] (the distance at which
    the env ends an episode as lost), read from the env the scenario builds."""
    env = gym.make(scenario.env_id, **scenario.env_kwargs)
    try:
        task = env.unwrapped.task  # type: ignore[attr-defined]
        return str(task.name), float(task.max_error)
    finally:
        env.close()


def reference_errors(
    episodes: Sequence[EpisodeResult], scenarios: Sequence[Scenario] = ()
) -> dict[str, float]:
    """``{scenario: the error that scores 0}``: the IQM ``rmse_pos_ss`` of the reference
    policy's episodes, or, for the path-following ones among ``scenarios``, their lost bound
    (module docstring)."""
    by: dict[str, list[float]] = {}
    for ep in episodes:
        if ep.policy == REFERENCE_POLICY and ep.applicable:
            v = float(ep.metrics.get(_m.HEADLINE, np.nan))
            if np.isfinite(v):
                by.setdefault(ep.scenario, []).append(v)
    out = {sc: float(stats.iqm(v)) for sc, v in by.items()}
    for sc in scenarios:
        if sc.name in out:
            task, bound = lost_bound(sc)
            if task == PATH_TASK:
                out[sc.name] = bound
    return out
