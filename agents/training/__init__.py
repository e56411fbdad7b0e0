"""Training agents: configs, algorithms, envs, callbacks, the evaluation, the CLI and sweeps.

* :func:`train` (:mod:`agents.training.trainer`): one run, ``train(TrainArgs(...))``
* :mod:`agents.training.config`: ``TrainArgs``, ``AgentConfig`` and the YAML configs
* :mod:`agents.training.algorithms`: SB3's PPO, SAC and TD3 and their hyperparameters
* :mod:`agents.training.envs`: the training envs (wrappers, shaping, vector env)
* :mod:`agents.training.callbacks`: the periodic evaluation and the checkpoints
* :mod:`agents.training.evaluation`: evaluating a policy on held-out seeds
* :mod:`agents.training.cli`: ``nh-envs train``
* :mod:`agents.training.sweep_config`, :mod:`agents.training.sweep`: ``nh-envs sweep``

``train`` and ``TrainArgs`` are imported on first use, so ``import agents.training.config``
does not import the trainer (nor torch).
"""

from __future__ import annotations

from typing import Any

__all__ = ["train", "TrainArgs"]


def __getattr__(name: str) -> Any:
    if name == "train":
        from .trainer import train

        return train
    if name == "TrainArgs":
        from .config import TrainArgs

        return TrainArgs
    raise AttributeError(f"module 'agents.training' has no attribute {name!r}")
