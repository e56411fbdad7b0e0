"""Stable-baselines3 agents for nh-envs: training, configs, residual agents, shipped agents.

``import agents`` is light (no torch, no stable-baselines3): they are imported when an agent is
trained or loaded. The package has three parts: :mod:`agents.training` (configs, algorithms,
training envs, callbacks, the evaluation, ``nh-envs train`` and ``nh-envs sweep``),
:mod:`agents.files` (the agent directory: card, schemas, safe and legacy formats, load, export)
and :mod:`agents.wrappers` (residual actions, observation features, the SB3 vector adapter);
:mod:`agents.plugin` is the entry point of ``nh_envs.policies``.

* ``agents.train(algo, env_id, env_kwargs, total_timesteps, seed, **options)`` -> the output
  directory; ``nh-envs train ...`` is the same (:mod:`agents.training.trainer`,
  :mod:`agents.training.cli`); its arguments and configs are :mod:`agents.training.config`,
  the algorithms :mod:`agents.training.algorithms`
* ``agents.load(path_or_name)`` -> :class:`agents.files.load.AgentPolicy` (SB3's ``predict``,
  ``observation_mode = "task"``, ``tasks``, ``wrap_env`` for residual agents)
* ``agents.load(name, seed=k)``: training seed ``k`` of a shipped agent; ``agents.seeds(name)``
  -> ``{seed: directory}`` of the seeds it ships (``agents/pretrained/<name>/seeds/<k>/``)
* ``agents.shipped()`` -> ``{name: directory}`` of the agents under ``agents/pretrained/``
* ``agents.ResidualWrapper(env, baseline="backstepping", scale=0.3)``
  (:mod:`agents.wrappers.residual`)
* ``agents.NativeVecEnv(env_id, n_envs, seed=None, **env_kwargs)``: nh-envs' batched vector env
  as an SB3 ``VecEnv`` (:mod:`agents.wrappers.vec_env`)

The old flat module paths (``agents.files.card``, ``agents.load`` ...) still import, with a
``DeprecationWarning``, for one release (:mod:`agents._compat`).
"""

from __future__ import annotations

import sys
from typing import Any

from . import _compat
from .files.load import AgentLoadError, AgentPolicy, load, seeds, shipped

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
    """Train one agent (``options``: the other fields of :class:`agents.training.config.TrainArgs`,
    e.g. ``out=``, ``config=``, ``residual=``); returns the output directory."""
    from .training.config import TrainArgs
    from .training.trainer import train as _train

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
        from .wrappers.residual import ResidualWrapper

        return ResidualWrapper
    if name == "NativeVecEnv":
        from .wrappers.vec_env import NativeVecEnv

        return NativeVecEnv
    if name == "TrainArgs":
        from .training.config import TrainArgs

        return TrainArgs
    raise AttributeError(f"module 'agents' has no attribute {name!r}")


_compat.install(sys.modules[__name__])  # the old flat module paths, for one release
