"""Residual agents: a classical baseline's torque plus a bounded learned correction.

``ResidualWrapper(env, baseline="backstepping", scale=0.1)`` turns an nh-envs env into one
whose action ``a ∈ [−1, 1]²`` is a *correction*::

    u_k = clip(π_b(z_k) + scale · g(ρ_k) · D(a_k), −1, 1)     (normalised torque τ / τ_max)

where ``π_b`` is the baseline (built on the env's *nominal* robot, like every baseline) run on
the measurement ``z_k = info["measurement_vector"]`` of the last observation, and fed
``episode_start`` at every reset; ``D`` is a dead zone of half-width :data:`DEAD_ZONE`
rescaled to stay onto ``[−1, 1]``: ``D(a) = sign(a) max(|a| − δ, 0) / (1 − δ)``; and
``g(ρ) = min(1, ρ / ρ_g)`` is an error gate on the *measured* position error ``ρ_k`` (the
distance from the measured pose to the reference in ``z_k``), ρ_g = :data:`GATE_RHO`.

**Observation** (residual policy learning, Silver et al. 2018; Johannink et al. 2019): the
env's ``"task"`` observation, then the baseline's action ``π_b(z_k)`` (2 entries: the agent
sees the action it corrects), then :data:`agents.wrappers.features.FEATURE_NAMES` (the leaky
integral of the tracking error and the nominal feed-forward torque: what a classical controller
uses to cancel a constant model error).

**Staying out of the way where the baseline is exact.** Six choices, together (why each one,
and what training showed without it: docs/training-notes.md, "Residual agents"):

1. the error gate ``g``: where the baseline tracks to well under ρ_g the correction is scaled
   down in proportion to the measured error, whatever the policy outputs; where the baseline
   leaves an error (a payload, slip, friction) the gate opens;
2. the correction is small: ``scale`` is a fraction of τ_max (0.1 in the shipped configs, at
   most :data:`MAX_SCALE`);
3. the policy mean's output layer starts at zero (:func:`zero_action_mean`, applied by the
   trainer to every residual run), so the untrained agent *is* the baseline, bit for bit;
4. the dead zone ``D``: a policy mean below δ in magnitude applies exactly no correction, so
   a small drift of the mean cannot move the baseline;
5. a training-only penalty ``−k_c |scale · D(a)|²`` on the applied correction
   (``reward_shaping: {correction: k_c}``, :class:`agents.training.envs.RewardTerms`);
6. the *envelope*: a correction is learned for one robot and one control step. The card of a
   residual agent records the nominal robot and ``dt`` of its training envs
   (:func:`trained_envelope`); on an env whose nominal robot or step differs (the papers'
   robots: Fierro & Lewis (1997), Dong & Xu (2001), Lang (2013)) the wrapper applies no
   correction at all and the agent *is* its baseline (``info["residual_active"]`` is False).
   A card without an envelope (older agents) corrects everywhere.

With ``a ≡ 0`` the wrapper reproduces the baseline exactly (tested).
``info["baseline_action"]`` holds ``π_b(z_k)``; ``info["residual_action"]`` the correction
that was applied.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any

import gymnasium as gym
import numpy as np

from nh_envs.params import RobotParams
from nh_envs.validation import known_keys, positive, real

from .features import FEATURE_NAMES, FeatureWrapper, TrackingFeatures, extend_box

__all__ = [
    "ResidualWrapper",
    "make_residual_baseline",
    "zero_action_mean",
    "dead_zone",
    "MAX_SCALE",
    "DEAD_ZONE",
    "GATE_RHO",
    "wrap_agent_env",
    "trained_envelope",
    "envelope_of",
    "check_envelope",
    "in_envelope",
]

#: the largest correction bound ``scale`` [fraction of the torque limit τ_max]
MAX_SCALE = 2.0
#: half-width δ of the correction's dead zone [fraction of ``scale``]
DEAD_ZONE = 0.1
#: the error gate's full-open position error ρ_g [m]
GATE_RHO = 2e-3


def dead_zone(a: np.ndarray, delta: float = DEAD_ZONE) -> np.ndarray:
    """``sign(a) max(|a| − δ, 0) / (1 − δ)`` of ``a`` clipped to ``[−1, 1]``."""
    a = np.clip(a, -1.0, 1.0)
    return (np.sign(a) * np.maximum(np.abs(a) - delta, 0.0) / (1.0 - delta)).astype(np.float32)


#: the physical fields of a robot: RobotParams' constructor arguments but the display name
_ROBOT_FIELDS = tuple(
    f.name for f in dataclasses.fields(RobotParams) if f.init and f.name != "name"
)


def _robot_dict(robot: RobotParams) -> dict[str, float]:
    return {name: float(getattr(robot, name)) for name in _ROBOT_FIELDS}


def trained_envelope(env: gym.Env[Any, Any]) -> dict[str, Any]:
    """``{"robot": {...}, "dt": ...}``: the nominal robot and control step of ``env``, what a
    residual agent trained on it records in its card (module docstring, choice 6)."""
    cfg = env.unwrapped.config  # type: ignore[attr-defined]
    return {"robot": _robot_dict(cfg.robot), "dt": float(cfg.dt)}


def envelope_of(env_id: str, env_kwargs: Mapping[str, Any]) -> dict[str, Any]:
    """:func:`trained_envelope` of ``gym.make(env_id, **env_kwargs)`` (what a card records
    of the envs its agent was trained on)."""
    env = gym.make(env_id, disable_env_checker=True, **dict(env_kwargs))
    try:
        return trained_envelope(env)
    finally:
        env.close()


def check_envelope(name: str, value: Any) -> dict[str, Any]:
    """A validated envelope (``name`` in the messages): a ``robot`` that builds a
    :class:`~nh_envs.params.RobotParams` and a positive ``dt`` [s]."""
    env = known_keys(name, value, ("robot", "dt"))
    if set(env) != {"robot", "dt"}:
        raise ValueError(f"{name} needs 'robot' and 'dt', got {sorted(env)}")
    robot = known_keys(f"{name}.robot", env["robot"], _ROBOT_FIELDS)
    try:
        RobotParams(**robot)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name}.robot: {exc}") from exc
    positive(f"{name}.dt", env["dt"], unit="s")
    return {"robot": dict(robot), "dt": float(env["dt"])}


def in_envelope(env: gym.Env[Any, Any], envelope: Mapping[str, Any] | None) -> bool:
    """Whether ``env``'s nominal robot and step are those of ``envelope`` (``None``: always)."""
    if envelope is None:
        return True
    here = trained_envelope(env)
    return bool(
        RobotParams(**envelope["robot"]) == RobotParams(**here["robot"])
        and math.isclose(float(envelope["dt"]), here["dt"], rel_tol=1e-12, abs_tol=0.0)
    )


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


def zero_action_mean(model: Any) -> None:
    """Zero the weights and bias of the policy mean's output layer of an SB3 model (PPO's
    ``action_net``; SAC's ``actor.mu``; TD3's last actor layer), so that the untrained residual
    agent's deterministic correction is exactly zero."""
    import torch

    pol = model.policy
    layers = []
    if hasattr(pol, "action_net"):
        layers.append(pol.action_net)
    if hasattr(pol, "actor") and hasattr(pol.actor, "mu"):
        mu = pol.actor.mu
        lin = [m for m in mu.modules() if isinstance(m, torch.nn.Linear)] if mu is not None else []
        layers.extend(lin[-1:])
    if hasattr(pol, "actor_target") and hasattr(pol.actor_target, "mu"):
        lin = [m for m in pol.actor_target.mu.modules() if isinstance(m, torch.nn.Linear)]
        layers.extend(lin[-1:])
    with torch.no_grad():
        for layer in layers:
            layer.weight.zero_()
            layer.bias.zero_()


class ResidualWrapper(gym.Wrapper[np.ndarray, np.ndarray, np.ndarray, np.ndarray]):
    """The env's action becomes the baseline's action plus a learned correction of at most
    ``scale``; the observation gains the baseline's action and the tracking features (module
    docstring)."""

    def __init__(
        self,
        env: gym.Env[Any, Any],
        baseline: str = "backstepping",
        scale: float = 0.1,
        gains: dict[str, Any] | None = None,
        envelope: Mapping[str, Any] | None = None,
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
        self.envelope = None if envelope is None else check_envelope("envelope", envelope)
        #: False off the envelope: no correction at all, the agent is its baseline (choice 6)
        self.active = in_envelope(env, self.envelope)
        self.features = TrackingFeatures(env)
        self.observation_space = extend_box(env.observation_space, 2 + len(FEATURE_NAMES))  # type: ignore[arg-type]
        self._base_action = np.zeros(2, dtype=np.float32)
        self._gate = 0.0
        names = list(env.unwrapped.measurement_names)  # type: ignore[attr-defined]
        self._rho_idx = [names.index(n) for n in ("x", "y", "ref_x", "ref_y")]

    def _measured_gate(self, info: dict[str, Any]) -> float:
        """``g(ρ) = min(1, ρ / ρ_g)`` of the measured position error (module docstring)."""
        x, y, xr, yr = (float(info["measurement_vector"][i]) for i in self._rho_idx)
        if not self.active:
            return 0.0
        return min(1.0, math.hypot(xr - x, yr - y) / GATE_RHO)

    def _baseline_action(self, info: dict[str, Any], episode_start: bool) -> np.ndarray:
        z = np.asarray(info["measurement_vector"], dtype=np.float32)[None, :]
        act, _ = self.baseline.predict(z, episode_start=np.array([episode_start]))
        return np.asarray(act, dtype=np.float32).reshape(2)

    def _observe(self, obs: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        return np.concatenate([obs, self._base_action, self.features(info)]).astype(np.float32)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        obs, info = self.env.reset(seed=seed, options=options)
        # the baseline is rebuilt from the (possibly randomized) nominal robot each episode
        self.baseline = make_residual_baseline(self.env, self.baseline_name, **self.gains)
        self.features.reset()
        self._base_action = self._baseline_action(info, True)
        self._gate = self._measured_gate(info)
        info["baseline_action"] = self._base_action.copy()
        info["residual_active"] = self.active
        return self._observe(obs, info), info

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        a = np.asarray(action, dtype=np.float32).reshape(2)
        if not np.all(np.isfinite(a)):
            raise ValueError(f"residual action must be finite, got {action!r}")
        correction = (self.scale * self._gate) * dead_zone(a)
        total = np.clip(self._base_action + correction, -1.0, 1.0)
        obs, reward, terminated, truncated, info = self.env.step(total)
        if "measurement_vector" in info:  # absent after a numerical failure
            self._base_action = self._baseline_action(info, False)
            self._gate = self._measured_gate(info)
        info["baseline_action"] = self._base_action.copy()
        info["residual_action"] = correction
        info["residual_active"] = self.active
        return self._observe(obs, info), float(reward), terminated, truncated, info


def wrap_agent_env(
    env: gym.Env[Any, Any],
    residual: Mapping[str, Any] | None,
    features: bool = False,
) -> gym.Env[Any, Any]:
    """The env an agent acts on, from its card: the residual wrapper (which carries the
    features itself) for a residual agent, :class:`FeatureWrapper` for a pure agent trained
    with ``features: true``, else ``env`` as is."""
    if residual:
        return ResidualWrapper(
            env,
            residual["baseline"],
            float(residual["scale"]),
            gains=residual.get("gains") or None,
            envelope=residual.get("envelope"),
        )
    if features:
        return FeatureWrapper(env)
    return env
