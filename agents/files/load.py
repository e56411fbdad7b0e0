"""Loading trained agents: ``agents.load(path_or_name)`` -> :class:`AgentPolicy`.

An agent directory (what ``nh-envs train --out DIR`` writes, and every shipped agent under
``agents/pretrained/<name>/``) is in the safe format (:mod:`agents.files.safe_format`)::

    card.json              how it was made, and what its policy is (agents.files.card_schema)
    model.safetensors      the policy's weights
    obs_normalization.npz  the observation-normalisation statistics (if the agent normalises)
    learning_curve.png     the learning curve

A shipped agent trained with several seeds also holds every seed, each a full agent
directory, under ``seeds/<k>/`` (``benchmarks/agent_seeds.py ship`` writes them); the top
directory is the median seed, so ``load(name)`` returns it and ``load(name, seed=k)`` any
other (:func:`seeds`).

Reading it runs no code the files could hold. An agent in the older, pickle-based files
(SB3's ``model.zip``, ``vecnormalize.pkl``: unpickling them runs any code they hold) is
refused with an :class:`AgentLoadError` that says so; it loads only with
``trust_pickle=True``, with a warning (:mod:`agents.files.legacy`), and ``nh-envs export`` converts
it once to the safe format.

:class:`AgentPolicy` has SB3's ``predict`` on batched *task* observations, normalises them with
the saved statistics, acts deterministically by default, and declares ``observation_mode =
"task"``, ``tasks`` and, for a residual agent, ``wrap_env(env)`` (the evaluator applies it).
A missing, corrupt, unsafe or version-mismatched file raises :class:`AgentLoadError` naming the
file and the problem (a card field of the wrong type names the field). torch and
stable-baselines3 are imported here, inside functions only.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

from nh_envs.evaluation.policy import PredictPolicy

from .card_schema import (
    CARD_FILE,
    CARD_FORMAT,
    LEGACY_CARD_FORMAT,
    AgentLoadError,
    read_card,
)

__all__ = [
    "AgentPolicy",
    "AgentLoadError",
    "load",
    "shipped",
    "seeds",
    "SEEDS_DIR",
    "read_card",
    "PRETRAINED_DIR",
    "CARD_FORMAT",
]

#: where the shipped agents live
PRETRAINED_DIR = Path(__file__).resolve().parents[1] / "pretrained"
#: files that name their agent directory (``load(".../model.safetensors")``)
AGENT_FILES = (CARD_FILE, "model.safetensors", "model.zip")
#: pickle-based files given on their own: refused, naming the risk
PICKLE_SUFFIXES = (".zip", ".pkl", ".pickle", ".pt", ".pth")
#: the folder of a shipped agent that holds every training seed (``seeds/<k>/``)
SEEDS_DIR = "seeds"


def shipped() -> dict[str, Path]:
    """The shipped agents: name -> directory (those with a card.json under agents/pretrained)."""
    if not PRETRAINED_DIR.is_dir():
        return {}
    return {
        p.name: p
        for p in sorted(PRETRAINED_DIR.iterdir())
        if p.is_dir() and (p / CARD_FILE).is_file()
    }


def seeds(name: str) -> dict[int, Path]:
    """A shipped agent's training seeds: seed -> agent directory (``seeds/<k>/`` with a
    card.json), in seed order; empty if it ships its median seed only."""
    ships = shipped()
    if name not in ships:
        raise AgentLoadError(f"{name}: not a shipped agent; shipped: {sorted(ships)}")
    root = ships[name] / SEEDS_DIR
    if not root.is_dir():
        return {}
    found = {
        int(p.name): p
        for p in root.iterdir()
        if p.is_dir() and p.name.isdigit() and (p / CARD_FILE).is_file()
    }
    return dict(sorted(found.items()))


def clone_policy(policy: Any) -> Any:
    """A fresh copy of an SB3 policy network (constructor parameters + state dict).

    ``copy.deepcopy`` of a policy fails once autograd has touched it; this never does.
    """
    import torch

    new = type(policy)(**policy._get_constructor_parameters())
    with torch.no_grad():
        new.load_state_dict(policy.state_dict())
    new.set_training_mode(False)
    return new


def _policy_action(policy: Any, obs: np.ndarray, deterministic: bool) -> np.ndarray:
    """SB3's ``BasePolicy.predict`` on a Box observation, without its per-call
    ``set_training_mode(False)``: that walks every module each step (a third of the cost of an
    evaluation step) and changes nothing here, as the network is put in eval mode once, when
    it is built or copied (:func:`clone_policy`, and the safe format's reader). The same
    ``obs_to_tensor``, ``_predict``, reshape, unscale or clip: the same numbers (``tests/test_agents.py``)."""
    import torch
    from gymnasium import spaces

    if policy.training:  # a network the caller trained after loading: SB3's own path
        return np.asarray(policy.predict(obs, deterministic=deterministic)[0])
    batch, vectorized = policy.obs_to_tensor(obs)
    with torch.no_grad():
        if deterministic and _gaussian_actor_critic(policy):
            # the mode of SB3's DiagGaussianDistribution is its mean, the action net's output:
            # ActorCriticPolicy._predict without building the distribution (half its cost)
            from stable_baselines3.common.policies import BaseModel

            features = BaseModel.extract_features(policy, batch, policy.pi_features_extractor)
            actions = policy.action_net(policy.mlp_extractor.forward_actor(features))
        else:
            actions = policy._predict(batch, deterministic=deterministic)
    actions = actions.cpu().numpy().reshape((-1, *policy.action_space.shape))
    if isinstance(policy.action_space, spaces.Box):
        if policy.squash_output:
            actions = policy.unscale_action(actions)
        else:
            actions = np.clip(actions, policy.action_space.low, policy.action_space.high)
    return actions if vectorized else actions.squeeze(axis=0)


def _gaussian_actor_critic(policy: Any) -> bool:
    """An SB3 ``ActorCriticPolicy`` (PPO, A2C) with a diagonal Gaussian head (no gSDE)."""
    from stable_baselines3.common.distributions import DiagGaussianDistribution
    from stable_baselines3.common.policies import ActorCriticPolicy

    return (
        isinstance(policy, ActorCriticPolicy)
        and type(policy.action_dist) is DiagGaussianDistribution
    )


class AgentPolicy(PredictPolicy):
    """A trained agent behind SB3's ``predict`` protocol (module docstring).

    ``model`` is an SB3 policy network (``model.policy`` of an algorithm), so a copy is cheap:
    the evaluator deep-copies the policy for every episode.
    """

    observation_mode = "task"

    def __init__(
        self,
        model: Any,
        obs_rms: Any = None,
        clip_obs: float = 10.0,
        epsilon: float = 1e-8,
        *,
        name: str = "agent",
        tasks: tuple[str, ...] = ("tracking",),
        residual: dict[str, Any] | None = None,
        card: dict[str, Any] | None = None,
        path: Path | None = None,
    ) -> None:
        self.model = model
        self.obs_rms = obs_rms
        self.clip_obs = float(clip_obs)
        self.epsilon = float(epsilon)
        self.name = name
        self.tasks = tuple(tasks)
        self.residual = dict(residual) if residual else None
        self.card = dict(card or {})
        self.path = path

    def normalize(self, obs: np.ndarray) -> np.ndarray:
        """The observation as the network saw it in training (VecNormalize's formula)."""
        if self.obs_rms is None:
            return obs.astype(np.float32)
        rms = self.obs_rms
        z = (obs - rms.mean) / np.sqrt(rms.var + self.epsilon)
        return np.clip(z, -self.clip_obs, self.clip_obs).astype(np.float32)

    def predict_action(
        self, observation: np.ndarray, episode_start: np.ndarray | None, deterministic: bool
    ) -> np.ndarray:
        obs = self.normalize(np.asarray(observation, dtype=np.float64))
        return np.asarray(_policy_action(self.model, obs, deterministic), dtype=np.float32)

    def __call__(self, observation: np.ndarray) -> np.ndarray:
        return self.predict(observation)[0]

    def __deepcopy__(self, memo: dict[int, Any]) -> AgentPolicy:
        import copy

        return AgentPolicy(
            clone_policy(self.model),
            copy.deepcopy(self.obs_rms, memo),
            self.clip_obs,
            self.epsilon,
            name=self.name,
            tasks=self.tasks,
            residual=copy.deepcopy(self.residual),
            card=self.card,
            path=self.path,
        )

    def wrap_env(self, env: Any) -> Any:
        """The env the agent acts on, rebuilt from its card: the residual wrapper for a
        residual agent, the feature wrapper for an agent trained with ``features: true``, else
        ``env`` (:func:`agents.wrappers.residual.wrap_agent_env`)."""
        config = self.card.get("config")
        features = bool(isinstance(config, dict) and config.get("features"))
        if not self.residual and not features:
            return env
        from ..wrappers.residual import wrap_agent_env

        return wrap_agent_env(env, self.residual, features)

    def __repr__(self) -> str:
        kind = f"residual {self.residual['baseline']}" if self.residual else "agent"
        return (
            f"AgentPolicy({self.name!r}, {self.card.get('algo', '?')}, {kind}, tasks={self.tasks})"
        )


def _resolve(path_or_name: str | os.PathLike[str]) -> Path:
    name = os.fspath(path_or_name)
    ships = shipped()
    if name in ships:
        return ships[name]
    p = Path(name)
    if p.is_file() and p.name in AGENT_FILES:
        p = p.parent
    if not p.exists():
        raise AgentLoadError(
            f"{name}: no such agent directory and not a shipped agent; shipped: {sorted(ships)}"
        )
    if not p.is_dir():
        if p.suffix.lower() in PICKLE_SUFFIXES:
            from .legacy import refusal

            raise refusal(p)
        raise AgentLoadError(f"{name}: not an agent directory (expected {CARD_FILE})")
    return p


def load(
    path_or_name: str | os.PathLike[str],
    device: str = "cpu",
    *,
    trust_pickle: bool = False,
    seed: int | None = None,
) -> AgentPolicy:
    """Load an agent directory or a shipped agent by name (module docstring); ``seed``: that
    training seed of a shipped agent (:func:`seeds`) instead of its median one.

    ``trust_pickle=True`` also loads an agent in the pickle-based files: unpickling runs any
    code the files hold (arbitrary code execution), so pass it only for files you trust.
    """
    import torch

    torch.set_num_threads(1)
    if seed is None:
        directory = _resolve(path_or_name)
    else:
        name = os.fspath(path_or_name)
        have = seeds(name)
        if seed not in have:
            raise AgentLoadError(
                f"{name}: no training seed {seed!r}; shipped seeds: {sorted(have) or 'none'}"
            )
        directory = have[seed]
    if not (directory / CARD_FILE).is_file() and (directory / "model.zip").is_file():
        from .legacy import PICKLE_RISK

        raise AgentLoadError(
            f"{directory / 'model.zip'}: a pickle-based stable-baselines3 model without "
            f"{CARD_FILE}; refused. If you trust it ({PICKLE_RISK}), convert it to the safe "
            f"format with: nh-envs export {directory} --env ID --out DIR"
        )
    card = read_card(directory)
    if card["format"] == LEGACY_CARD_FORMAT:
        from .legacy import MODEL_FILE, load_legacy, refusal

        if not trust_pickle:
            raise refusal(directory / MODEL_FILE)
        policy, obs_rms, clip_obs, eps = load_legacy(directory, card, device)
    else:
        from .safe_format import load_agent

        policy, obs_rms, clip_obs, eps = load_agent(directory, card, device)
    return AgentPolicy(
        policy,
        obs_rms,
        clip_obs,
        eps,
        name=str(card.get("name") or directory.name),
        tasks=(str(card["task"]),),
        residual=card.get("residual"),
        card=card,
        path=directory,
    )
