"""The weak reference of the normalized score: zero torque (:mod:`nh_envs.bench.protocol`).

:class:`ZeroTorque` is a policy factory whose policy always applies zero torque: the robot is
left to its initial velocity, friction and disturbances. The bench runs it on every scenario
and seed beside the policies (its episodes are in ``episodes.jsonl``, never in the tables), and
its IQM ``rmse_pos_ss`` per scenario is the error that scores 0.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..evaluation import EpisodeResult
from ..evaluation import metrics as _m
from . import stats
from .protocol import REFERENCE_POLICY

__all__ = ["ZeroTorque", "reference_errors"]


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


def reference_errors(episodes: Sequence[EpisodeResult]) -> dict[str, float]:
    """``{scenario: IQM rmse_pos_ss}`` of the reference policy's episodes."""
    by: dict[str, list[float]] = {}
    for ep in episodes:
        if ep.policy == REFERENCE_POLICY and ep.applicable:
            v = float(ep.metrics.get(_m.HEADLINE, np.nan))
            if np.isfinite(v):
                by.setdefault(ep.scenario, []).append(v)
    return {sc: float(stats.iqm(v)) for sc, v in by.items()}
