"""The stable-baselines3 algorithms an agent is trained with, and their hyperparameters.

:data:`ALGOS` is the one list of algorithm ids (configs, ``nh-envs train --algo``, cards);
:func:`algo_class` maps an id to SB3's class and :func:`build_model` makes the algorithm of a
config with its hyperparameters translated from YAML to what SB3 takes (``"lin_3e-4"``: a
linear schedule from 3e-4 to 0; ``activation_fn: tanh``: ``torch.nn.Tanh``; ``train_freq:
[1, episode]``: a tuple; ``action_noise: {sigma: 0.1}``: Gaussian noise). The algorithms run
as SB3 ships them. torch and stable-baselines3 are imported inside the functions only.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Protocol

import numpy as np

from nh_envs.validation import choice

__all__ = ["ALGOS", "check_algo", "algo_class", "build_model"]

#: the algorithm ids: stable-baselines3's PPO, SAC and TD3
ALGOS = ("ppo", "sac", "td3")


class ModelConfig(Protocol):
    """What :func:`build_model` reads of an :class:`agents.training.config.AgentConfig`."""

    @property
    def algo(self) -> str: ...

    @property
    def hyperparams(self) -> Mapping[str, Any]: ...


def check_algo(name: str, value: Any) -> str:
    """``value`` if it is one of :data:`ALGOS` (the error names ``name`` and the choices)."""
    return choice(name, value, ALGOS)


def algo_class(algo: str) -> Any:
    """SB3's class of an algorithm id (``"ppo"`` -> ``stable_baselines3.PPO``)."""
    import stable_baselines3 as sb3

    return getattr(sb3, check_algo("algo", algo).upper())


def _schedule(value: Any) -> Any:
    from stable_baselines3.common.utils import LinearSchedule

    if isinstance(value, str) and value.startswith("lin_"):
        return LinearSchedule(float(value[4:]), 0.0, 1.0)
    return value


def _policy_kwargs(pk: Mapping[str, Any] | None) -> dict[str, Any]:
    import torch

    out = dict(pk or {})
    act = out.get("activation_fn")
    if isinstance(act, str):
        acts = {"tanh": torch.nn.Tanh, "relu": torch.nn.ReLU, "elu": torch.nn.ELU}
        out["activation_fn"] = acts[choice("policy_kwargs.activation_fn", act, sorted(acts))]
    return out


def build_model(cfg: ModelConfig, venv: Any, seed: int, tensorboard_log: str | None) -> Any:
    """The SB3 algorithm of ``cfg`` with its hyperparameters (values as SB3 takes them)."""
    hp = dict(cfg.hyperparams)
    hp["policy_kwargs"] = _policy_kwargs(hp.get("policy_kwargs"))
    for key in ("learning_rate", "clip_range"):
        if key in hp:
            hp[key] = _schedule(hp[key])
    if "train_freq" in hp and isinstance(hp["train_freq"], list):
        hp["train_freq"] = (int(hp["train_freq"][0]), str(hp["train_freq"][1]))
    noise = hp.pop("action_noise", None)
    if noise is not None:
        from stable_baselines3.common.noise import NormalActionNoise

        sigma = float(noise.get("sigma", 0.1)) if isinstance(noise, Mapping) else float(noise)
        n = venv.action_space.shape[0]
        hp["action_noise"] = NormalActionNoise(np.zeros(n), sigma * np.ones(n))
    cls = algo_class(cfg.algo)
    try:
        return cls(
            "MlpPolicy",
            venv,
            seed=seed,
            verbose=0,
            device="cpu",
            tensorboard_log=tensorboard_log,
            **hp,
        )
    except TypeError as exc:
        raise TypeError(f"{cfg.algo} hyperparams: {exc}") from None
