"""The training envs: ``gym.make`` of the id, the residual wrapper, reward shaping, lean infos.

:func:`make_training_venv` builds what an agent trains on: ``n_envs`` in-process envs, env
``i`` seeded with the ``i``-th seed SB3 hands out (``seed + i``), in one of (``cfg.vec_env``)

* ``dummy``: SB3's ``DummyVecEnv`` of single envs, each
  ``gym.make(env_id, **env_kwargs) -> [ResidualWrapper | FeatureWrapper] -> [DistanceShaping]
  -> [RewardTerms] -> LeanInfo -> Monitor``;
* ``native``: :class:`agents.wrappers.vec_env.NativeVecEnv`, nh-envs' batched vector env with the same
  SB3 semantics, the lean infos and the Monitor's statistics built in and ``DistanceShaping``
  applied batched (the residual and feature wrappers and the other reward terms run per env:
  such agents train in ``dummy``);

and ``VecNormalize`` over them when the config asks for it. The wrappers are used in training
only: the evaluation (:mod:`agents.training.evaluation`) runs the env's own reward and infos.
stable-baselines3 is imported inside the functions.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any

import gymnasium as gym

from .config import AgentConfig, ResidualConfig

__all__ = [
    "LeanInfo",
    "DistanceShaping",
    "RewardTerms",
    "SHAPING_KEYS",
    "make_env_fn",
    "make_training_venv",
    "training_randomize",
    "monitor_rows",
    "TRAINING_INFO_KEYS",
]

#: the keys of ``AgentConfig.reward_shaping``: ``distance`` [1/m] (:class:`DistanceShaping`);
#: ``kernel`` (weight), ``kernel_sigma`` [m] and ``correction`` [1/τ_max²] (:class:`RewardTerms`)
SHAPING_KEYS = ("distance", "kernel", "kernel_sigma", "correction")
#: the default width of the broad kernel [m]
KERNEL_SIGMA = 1.0

#: the info keys training keeps (the Monitor and the shaping read only these)
TRAINING_INFO_KEYS = ("position_error", "heading_error", "numerical_failure")


class LeanInfo(gym.Wrapper[Any, Any, Any, Any]):
    """Keeps only :data:`TRAINING_INFO_KEYS` of the infos in training: SB3's ``DummyVecEnv``
    deep-copies every step's infos, and the full measurement dict is costly to copy
    (docs/training-notes.md)."""

    def reset(self, **kw: Any) -> Any:
        obs, info = self.env.reset(**kw)
        return obs, {k: info[k] for k in TRAINING_INFO_KEYS if k in info}

    def step(self, action: Any) -> Any:
        obs, r, term, trunc, info = self.env.step(action)
        return obs, r, term, trunc, {k: info[k] for k in TRAINING_INFO_KEYS if k in info}


class DistanceShaping(gym.Wrapper[Any, Any, Any, Any]):
    """Potential-based shaping F = γ Φ(s') − Φ(s), Φ = −k ρ with ρ the env's
    ``position_error`` [m] and Φ(terminal) = 0 (Ng, Harada & Russell 1999: the optimal policy
    is unchanged; ``AgentConfig.reward_shaping``)."""

    def __init__(self, env: gym.Env[Any, Any], k: float, gamma: float) -> None:
        super().__init__(env)
        self.k = k  # the potential's slope [1/m]
        self.gamma = gamma  # the discount factor of the trained algorithm
        self._phi = 0.0

    def reset(self, **kw: Any) -> Any:
        obs, info = self.env.reset(**kw)
        self._phi = -self.k * float(info["position_error"])
        return obs, info

    def step(self, action: Any) -> Any:
        obs, r, term, trunc, info = self.env.step(action)
        err = info.get("position_error", math.nan)
        if math.isfinite(err):
            phi = 0.0 if term else -self.k * float(err)  # Φ(terminal) = 0
            r = float(r) + self.gamma * phi - self._phi
            self._phi = phi
        return obs, r, term, trunc, info


class RewardTerms(gym.Wrapper[Any, Any, Any, Any]):
    """Training-only reward terms added to the env's reward, per step:

    * ``+ kernel · exp(−(ρ / kernel_sigma)²)``: a broad kernel of the position error ρ [m]
      (the env's Gaussian has σ = 0.1 m: beyond ≈ 0.3 m its reward is flat, and PPO can sit on
      the "stand still and face the reference" plateau); a gradient from any start;
    * ``− correction · |c|²`` with ``c`` the applied residual correction
      (``info["residual_action"]``, in τ_max units): the residual agent pays for every
      correction, so it corrects only where that buys tracking
      (:mod:`agents.wrappers.residual`, choice 5).
    """

    def __init__(
        self,
        env: gym.Env[Any, Any],
        kernel: float = 0.0,
        kernel_sigma: float = KERNEL_SIGMA,
        correction: float = 0.0,
    ) -> None:
        super().__init__(env)
        self.kernel = float(kernel)  # weight of the broad kernel (per step)
        self.kernel_sigma = float(kernel_sigma)  # its width [m]
        self.correction = float(correction)  # weight of |c|² [1/τ_max²]

    def step(self, action: Any) -> Any:
        obs, r, term, trunc, info = self.env.step(action)
        err = info.get("position_error", math.nan)
        if self.kernel and math.isfinite(err):
            r = float(r) + self.kernel * math.exp(-((float(err) / self.kernel_sigma) ** 2))
        c = info.get("residual_action")
        if self.correction and c is not None:
            r = float(r) - self.correction * float(c[0] * c[0] + c[1] * c[1])
        return obs, r, term, trunc, info


def make_env_fn(
    env_id: str,
    env_kwargs: Mapping[str, Any],
    residual: ResidualConfig | None,
    shaping: Mapping[str, float] | None = None,
    gamma: float = 0.99,
    features: bool = False,
) -> Any:
    """A thunk for one training env (a ``Monitor``-wrapped ``gym.make``, residual if asked,
    with the tracking features if asked: :mod:`agents.wrappers.features`)."""

    def thunk() -> Any:
        from stable_baselines3.common.monitor import Monitor

        import nh_envs  # noqa: F401  (registers the ids)

        from ..wrappers.residual import wrap_agent_env

        env = gym.make(env_id, disable_env_checker=True, **dict(env_kwargs))
        res = None if residual is None else dataclasses.asdict(residual)
        env = wrap_agent_env(env, res, features)
        sh = dict(shaping or {})
        if sh.get("distance"):
            env = DistanceShaping(env, float(sh["distance"]), gamma)
        if sh.get("kernel") or sh.get("correction"):
            env = RewardTerms(
                env,
                kernel=float(sh.get("kernel", 0.0)),
                kernel_sigma=float(sh.get("kernel_sigma", KERNEL_SIGMA)),
                correction=float(sh.get("correction", 0.0)),
            )
        return Monitor(LeanInfo(env))

    return thunk


def make_training_venv(
    env_id: str, env_kwargs: Mapping[str, Any], cfg: AgentConfig, gamma: float
) -> Any:
    """``cfg.n_envs`` training envs in ``cfg.vec_env`` (``None``: ``dummy``), under
    ``VecNormalize`` if enabled."""
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    venv: Any
    if cfg.vec_env == "native":
        from ..wrappers.vec_env import NativeVecEnv

        rs = dict(cfg.reward_shaping or {})
        if cfg.residual is not None or cfg.features or set(rs) - {"distance"}:
            raise ValueError(
                "vec_env 'native' runs no residual or feature wrapper and no reward term but "
                "the distance shaping: use vec_env: dummy"
            )
        shaping = (float(rs["distance"]), gamma) if rs else None
        venv = NativeVecEnv(env_id, cfg.n_envs, shaping=shaping, **dict(env_kwargs))
    else:
        venv = DummyVecEnv(
            [
                make_env_fn(
                    env_id, env_kwargs, cfg.residual, cfg.reward_shaping, gamma, cfg.features
                )
                for _ in range(cfg.n_envs)
            ]
        )
    nz = cfg.normalize
    if nz.enabled:
        venv = VecNormalize(
            venv,
            norm_obs=nz.norm_obs,
            norm_reward=nz.norm_reward,
            clip_obs=nz.clip_obs,
            clip_reward=nz.clip_reward,
            gamma=gamma,
        )
    return venv


def training_randomize(venv: Any) -> Any:
    """The randomization ranges of the training envs (``None`` if the env has none)."""
    try:
        return venv.get_attr("randomize", indices=[0])[0]
    except AttributeError:
        return None


def monitor_rows(venv: Any) -> list[tuple[int, float]]:
    """(cumulative env steps at the episode's end, return) of every finished training episode,
    in the order they ended (the ``Monitor`` statistics of each training env)."""
    eps: list[tuple[float, int, float]] = []
    for rews, lens, times in zip(
        venv.env_method("get_episode_rewards"),
        venv.env_method("get_episode_lengths"),
        venv.env_method("get_episode_times"),
    ):
        for r, ln, t in zip(rews, lens, times):
            eps.append((t, int(ln), float(r)))
    eps.sort()
    rows, total = [], 0
    for _, ln, r in eps:
        total += ln
        rows.append((total, r))
    return rows
