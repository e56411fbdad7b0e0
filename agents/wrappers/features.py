"""Observation features for learned tracking agents: what a classical controller uses.

The env's ``"task"`` observation (unchanged, ``nh_envs.sim.tasks``) holds the tracking errors, the
velocities and the reference's velocities and accelerations, but no memory: a policy on it
cannot cancel a constant model error (a payload, a wheel radius, a friction torque) the way an
integral term does. :class:`TrackingFeatures` computes, from ``info["measurement_vector"]``
(the measured pose, i.e. what a controller sees) and the env's *nominal* robot:

* ``int_e1, int_e2, int_e3``: the leaky integral of the robot-frame tracking error
  ``e = (e1, e2, sin e3)`` (Kanayama et al. 1990; docs/controllers.md, "1. Kanayama kinematic
  tracking law"), ``I_{k+1} = clip(λ I_k + dt e_k, ±I_max)`` with ``λ = exp(−dt / T_leak)``,
  reset at every episode start, divided by ``I_max`` (so in ``[−1, 1]``);
* ``ff_R, ff_L``: the reference's feed-forward torque from the nominal inverse dynamics
  ``τ_ff = inverse_dynamics(v_r, ω_r, v̇_r, ω̇_r, nominal)`` (docs/models.md, "Rigid model";
  Fierro & Lewis 1997, eq. (19)), divided by the torque limit τ_max.

:class:`FeatureWrapper` appends them to the observation of any ``"task"``-observation env
(a pure agent). :class:`agents.wrappers.residual.ResidualWrapper` appends them too, after the baseline's
action. The features are deterministic functions of the measurements and the nominal model,
so an agent's env is rebuilt exactly from its card (:func:`agents.wrappers.residual.wrap_agent_env`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import gymnasium as gym
import numpy as np

from nh_envs.dynamics.rigid import inverse_dynamics
from nh_envs.sim.measurement import MEASUREMENT_NAMES, MeasurementLayout
from nh_envs.validation import positive

__all__ = [
    "TrackingFeatures",
    "FeatureWrapper",
    "FEATURE_NAMES",
    "extend_box",
    "T_LEAK",
    "I_MAX",
]

# the measurement fields the features read, by their group in info["measurement"] (the core's
# layout applied to the names): the pose, the reference pose, velocities and accelerations
_NAMES = MeasurementLayout().info(MEASUREMENT_NAMES)
_READ: tuple[str, ...] = (
    *_NAMES["pose"],
    *_NAMES["reference"]["pose"],
    *_NAMES["reference"]["velocity"],
    *_NAMES["reference"]["acceleration"],
)

#: the appended feature names, in order
FEATURE_NAMES = ("int_e1", "int_e2", "int_e3", "ff_R", "ff_L")
#: time constant of the integral's leak [s]
T_LEAK = 5.0
#: bound of the integral [m s] (and [s] for the heading term); the feature is I / I_MAX
I_MAX = 0.5


def extend_box(space: gym.spaces.Box, n: int, bound: float = 10.0) -> gym.spaces.Box:
    """``space`` with ``n`` more entries in ``[−bound, bound]``."""
    lo = np.concatenate([space.low, np.full(n, -bound, dtype=np.float32)]).astype(np.float32)
    hi = np.concatenate([space.high, np.full(n, bound, dtype=np.float32)]).astype(np.float32)
    return gym.spaces.Box(lo, hi, dtype=np.float32)


class TrackingFeatures:
    """The integral and feed-forward features of one env (module docstring)."""

    def __init__(self, env: gym.Env[Any, Any], t_leak: float = T_LEAK, i_max: float = I_MAX):
        positive("TrackingFeatures.t_leak", t_leak, unit="s")
        positive("TrackingFeatures.i_max", i_max)
        base = env.unwrapped
        names = list(base.measurement_names)  # type: ignore[attr-defined]
        self._idx = [names.index(n) for n in _READ]
        self.env = base
        self.dt = float(base.config.dt)  # type: ignore[attr-defined]
        self.leak = math.exp(-self.dt / float(t_leak))
        self.i_max = float(i_max)
        self.integral = np.zeros(3)

    def reset(self) -> None:
        self.integral = np.zeros(3)

    def __call__(self, info: Mapping[str, Any]) -> np.ndarray:
        """The features after this step's measurement (the integral includes its error)."""
        if "measurement_vector" not in info:  # a numerical failure (the episode ends)
            return np.zeros(len(FEATURE_NAMES), dtype=np.float32)
        z = np.asarray(info["measurement_vector"], dtype=np.float64)
        x, y, th, xr, yr, thr, vr, wr, dvr, dwr = (float(z[i]) for i in self._idx)
        c, s = math.cos(th), math.sin(th)
        dx, dy = xr - x, yr - y
        e = np.array([c * dx + s * dy, -s * dx + c * dy, math.sin(thr - th)])
        self.integral = np.clip(self.leak * self.integral + self.dt * e, -self.i_max, self.i_max)
        feat = np.empty(len(FEATURE_NAMES), dtype=np.float32)
        feat[:3] = self.integral / self.i_max
        nominal = self.env.nominal_robot  # type: ignore[attr-defined]
        tau_r, tau_l = inverse_dynamics(vr, wr, dvr, dwr, nominal)
        feat[3] = float(tau_r) / nominal.torque_limit
        feat[4] = float(tau_l) / nominal.torque_limit
        return feat


class FeatureWrapper(gym.Wrapper[np.ndarray, np.ndarray, np.ndarray, np.ndarray]):
    """The env's ``"task"`` observation followed by :data:`FEATURE_NAMES` (module docstring)."""

    def __init__(self, env: gym.Env[Any, Any]) -> None:
        super().__init__(env)
        if env.unwrapped.observation_mode != "task":  # type: ignore[attr-defined]
            raise ValueError("FeatureWrapper needs the env's 'task' observation")
        self.features = TrackingFeatures(env)
        self.observation_space = extend_box(env.observation_space, len(FEATURE_NAMES))  # type: ignore[arg-type]

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        obs, info = self.env.reset(seed=seed, options=options)
        self.features.reset()
        return np.concatenate([obs, self.features(info)]).astype(np.float32), info

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        obs = np.concatenate([obs, self.features(info)]).astype(np.float32)
        return obs, float(reward), terminated, truncated, info
