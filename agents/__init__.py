"""Stable-baselines3 agents for nh-envs: training, configs, residual agents, shipped agents.

``import agents`` is light (no torch, no stable-baselines3): they are imported when an agent is
trained or loaded.

* ``agents.train(algo, env_id, env_kwargs, total_timesteps, seed, **options)`` -> the output
  directory; ``nh-envs train ...`` is the same (:mod:`agents.training`, :mod:`agents.cli`);
  its arguments and configs are :mod:`agents.config`, the algorithms :mod:`agents.algorithms`
* ``agents.load(path_or_name)`` -> :class:`agents.load.AgentPolicy` (SB3's ``predict``,
  ``observation_mode = "task"``, ``tasks``, ``wrap_env`` for residual agents)
* ``agents.load(name, seed=k)``: training seed ``k`` of a shipped agent; ``agents.seeds(name)``
  -> ``{seed: directory}`` of the seeds it ships (``agents/pretrained/<name>/seeds/<k>/``)
* ``agents.shipped()`` -> ``{name: directory}`` of the agents under ``agents/pretrained/``
* ``agents.ResidualWrapper(env, baseline="backstepping", scale=0.3)`` (:mod:`agents.residual`)
* ``agents.NativeVecEnv(env_id, n_envs, seed=None, **env_kwargs)``: nh-envs' batched vector env
  as an SB3 ``VecEnv`` (:mod:`agents.vec_env`)
"""

from __future__ import annotations

from typing import Any

from .load import AgentLoadError, AgentPolicy, load, seeds, shipped

__all__ = [
    "load",
    "seeds",
    "shipped",
    "train",
    "TrainArgs",
    "ResidualWrapper",
    "NativeVecEnv",
    "AgentPolicy",
    "AgentLoadError",
]


def train(
    algo: str,
    env_id: str = "nh_envs/Tracking-v0",
    env_kwargs: dict[str, Any] | None = None,
    total_timesteps: int | None = None,
    seed: int = 0,
    **options: Any,
) -> Any:
    """Train one agent (``options``: the other fields of :class:`agents.config.TrainArgs`,
    e.g. ``out=``, ``config=``, ``residual=``); returns the output directory."""
    from .config import TrainArgs
    from .training import train as _train

    args = TrainArgs(
        algo=algo,
        env=env_id,
        env_kwargs=dict(env_kwargs or {}),
        timesteps=total_timesteps,
        seed=seed,
        **options,
    )
    return _train(args)


def __getattr__(name: str) -> Any:  # lazy: gymnasium wrappers and the trainer on demand
    if name == "ResidualWrapper":
        from .residual import ResidualWrapper

        return ResidualWrapper
    if name == "NativeVecEnv":
        from .vec_env import NativeVecEnv

        return NativeVecEnv
    if name == "TrainArgs":
        from .config import TrainArgs

        return TrainArgs
    raise AttributeError(f"module 'agents' has no attribute {name!r}")
