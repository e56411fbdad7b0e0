"""Residual agents: a classical baseline's torque plus a bounded learned correction.

``ResidualWrapper(env, baseline="backstepping", scale=0.3)`` turns an nh-envs env into one
whose action ``a ∈ [−1, 1]²`` is a *correction*::

    u_k = clip(π_b(z_k) + scale · a_k, −1, 1)        (normalised torque τ / τ_max)

where ``π_b`` is the baseline (built on the env's *nominal* robot, like every baseline) run on
the measurement ``z_k = info["measurement_vector"]`` of the last observation, and fed
``episode_start`` at every reset. With ``a ≡ 0`` the wrapper reproduces the baseline exactly
(tested). The observation is the env's ``"task"`` observation, unchanged.

``info["baseline_action"]`` holds ``π_b(z_k)``; ``info["residual_action"]`` the correction
``scale · a_k`` that was applied.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from nh_envs.validation import real

__all__ = ["ResidualWrapper", "make_residual_baseline", "MAX_SCALE"]

#: the largest correction bound ``scale`` [fraction of the torque limit τ_max]
MAX_SCALE = 2.0


def make_residual_baseline(env: Any, baseline: str, **gains: Any) -> Any:
    """The baseline a residual agent corrects, built for ``env`` on its measurement vector."""
    from baselines.base import make_baseline

    base = env.unwrapped
    return make_baseline(
        baseline,
        nominal=base.nominal_robot,
        observation_names=base.measurement_names,
        dt=base.config.dt,
        task=base.config.task,
        **gains,
    )


class ResidualWrapper(gym.Wrapper[np.ndarray, np.ndarray, np.ndarray, np.ndarray]):
    """The env's action becomes the baseline's action plus a learned correction of at most
    ``scale`` (module docstring)."""

    def __init__(
        self,
        env: gym.Env[Any, Any],
        baseline: str = "backstepping",
        scale: float = 0.3,
        gains: dict[str, Any] | None = None,
    ) -> None:
        super().__init__(env)
        real("ResidualWrapper.scale", scale, lo=0.0, hi=MAX_SCALE, unit="fraction of τ_max")
        if env.unwrapped.observation_mode != "task":  # type: ignore[attr-defined]
            raise ValueError(
                "ResidualWrapper needs the env's 'task' observation (the baseline reads "
                "info['measurement_vector']); make the env with observation='task'"
            )
        self.baseline_name = str(baseline)
        self.scale = float(scale)
        self.gains = dict(gains or {})
        self.baseline = make_residual_baseline(env, self.baseline_name, **self.gains)
        self._base_action = np.zeros(2, dtype=np.float32)

    def _baseline_action(self, info: dict[str, Any], episode_start: bool) -> np.ndarray:
        z = np.asarray(info["measurement_vector"], dtype=np.float32)[None, :]
        act, _ = self.baseline.predict(z, episode_start=np.array([episode_start]))
        return np.asarray(act, dtype=np.float32).reshape(2)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        obs, info = self.env.reset(seed=seed, options=options)
        # the baseline is rebuilt from the (possibly randomized) nominal robot each episode
        self.baseline = make_residual_baseline(self.env, self.baseline_name, **self.gains)
        self._base_action = self._baseline_action(info, True)
        info["baseline_action"] = self._base_action.copy()
        return obs, info

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        a = np.asarray(action, dtype=np.float32).reshape(2)
        if not np.all(np.isfinite(a)):
            raise ValueError(f"residual action must be finite, got {action!r}")
        correction = self.scale * np.clip(a, -1.0, 1.0)
        total = np.clip(self._base_action + correction, -1.0, 1.0)
        obs, reward, terminated, truncated, info = self.env.step(total)
        if "measurement_vector" in info:  # absent after a numerical failure
            self._base_action = self._baseline_action(info, False)
        info["baseline_action"] = self._base_action.copy()
        info["residual_action"] = correction
        return obs, float(reward), terminated, truncated, info
