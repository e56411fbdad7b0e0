"""Loading trained agents: ``agents.load(path_or_name)`` -> :class:`AgentPolicy`.

An agent directory (what ``nh-envs train --out DIR`` writes, and every shipped agent under
``agents/pretrained/<name>/``) holds

    card.json             how it was made (command, seed, timesteps, versions, metrics, ranges)
    model.zip             the SB3 model
    vecnormalize.pkl      the observation-normalisation statistics (if the run normalised)
    learning_curve.png    the learning curve

:class:`AgentPolicy` has SB3's ``predict`` on batched *task* observations, normalises them with
the saved statistics, acts deterministically by default, and declares ``observation_mode =
"task"``, ``tasks`` and, for a residual agent, ``wrap_env(env)`` (the evaluator applies it).
A missing, corrupt or version-mismatched file raises :class:`AgentLoadError` naming the file
and the problem. torch and stable-baselines3 are imported here, inside functions only.
"""

from __future__ import annotations

import json
import os
import pickle
from pathlib import Path
from typing import Any

import numpy as np

from .algorithms import algo_class, check_algo

__all__ = ["AgentPolicy", "AgentLoadError", "load", "shipped", "PRETRAINED_DIR", "CARD_FORMAT"]

#: the card format this version writes and reads
CARD_FORMAT = 1
#: where the shipped agents live
PRETRAINED_DIR = Path(__file__).resolve().parent / "pretrained"


class AgentLoadError(ValueError):
    """An agent file is missing, corrupt or from an incompatible version."""


def shipped() -> dict[str, Path]:
    """The shipped agents: name -> directory (those with a card.json under agents/pretrained)."""
    if not PRETRAINED_DIR.is_dir():
        return {}
    return {
        p.name: p
        for p in sorted(PRETRAINED_DIR.iterdir())
        if p.is_dir() and (p / "card.json").is_file()
    }


def read_card(directory: Path) -> dict[str, Any]:
    card_path = directory / "card.json"
    if not card_path.is_file():
        raise AgentLoadError(f"{card_path}: missing (an agent directory needs card.json)")
    try:
        card = json.loads(card_path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise AgentLoadError(f"{card_path}: corrupt ({exc})") from None
    if not isinstance(card, dict):
        raise AgentLoadError(f"{card_path}: corrupt (not a JSON object)")
    fmt = card.get("format")
    if fmt != CARD_FORMAT:
        raise AgentLoadError(
            f"{card_path}: card format {fmt!r}, this nh-envs reads format {CARD_FORMAT}; "
            "retrain the agent with this version (its card records the command)"
        )
    for key in ("algo", "env_id", "task"):
        if key not in card:
            raise AgentLoadError(f"{card_path}: corrupt (no {key!r} field)")
    try:
        check_algo("algo", card["algo"])
    except ValueError as exc:  # InvalidTypeError is a ValueError too
        raise AgentLoadError(f"{card_path}: {exc}") from None
    sb3_card = str(card.get("versions", {}).get("stable_baselines3", ""))
    import stable_baselines3 as sb3

    if sb3_card and sb3_card.split(".")[0] != sb3.__version__.split(".")[0]:
        raise AgentLoadError(
            f"{card_path}: trained with stable-baselines3 {sb3_card}, installed "
            f"{sb3.__version__} (major versions differ); install stable-baselines3=={sb3_card}"
        )
    return card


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


class AgentPolicy:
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

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        obs = np.asarray(observation, dtype=np.float64)
        action, _ = self.model.predict(self.normalize(obs), deterministic=deterministic)
        return np.asarray(action, dtype=np.float32), state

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
        """The env the agent acts on: the residual wrapper for a residual agent, else ``env``."""
        if not self.residual:
            return env
        from .residual import ResidualWrapper

        return ResidualWrapper(
            env,
            self.residual["baseline"],
            float(self.residual["scale"]),
            gains=self.residual.get("gains") or None,
        )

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
    if p.is_file() and p.name in ("model.zip", "card.json"):
        p = p.parent
    if not p.exists():
        raise AgentLoadError(
            f"{name}: no such agent directory and not a shipped agent; shipped: {sorted(ships)}"
        )
    if not p.is_dir():
        raise AgentLoadError(f"{name}: not an agent directory (expected card.json, model.zip)")
    return p


def load(path_or_name: str | os.PathLike[str], device: str = "cpu") -> AgentPolicy:
    """Load an agent directory or a shipped agent by name (module docstring)."""
    import torch

    torch.set_num_threads(1)
    directory = _resolve(path_or_name)
    card = read_card(directory)
    model_path = directory / "model.zip"
    if not model_path.is_file():
        raise AgentLoadError(f"{model_path}: missing (the SB3 model of the agent)")
    try:
        # off-policy models would allocate their replay buffer: a prediction needs none
        custom = {} if card["algo"] == "ppo" else {"buffer_size": 1}
        model = algo_class(card["algo"]).load(str(model_path), device=device, custom_objects=custom)
    except Exception as exc:  # SB3 raises many types for a damaged zip
        raise AgentLoadError(
            f"{model_path}: corrupt or incompatible ({type(exc).__name__}: {exc})"
        ) from None
    obs_rms, clip_obs, eps = None, 10.0, 1e-8
    norm = card.get("normalize") or {}
    if norm.get("norm_obs"):
        vn_path = directory / "vecnormalize.pkl"
        if not vn_path.is_file():
            raise AgentLoadError(f"{vn_path}: missing (the card says observations are normalised)")
        try:
            with vn_path.open("rb") as fh:
                vn = pickle.load(fh)
            obs_rms, clip_obs, eps = vn.obs_rms, float(vn.clip_obs), float(vn.epsilon)
            n_obs = int(np.asarray(obs_rms.mean).shape[-1])
        except Exception as exc:
            raise AgentLoadError(f"{vn_path}: corrupt ({type(exc).__name__}: {exc})") from None
        expected = model.observation_space.shape[0]
        if n_obs != expected:
            raise AgentLoadError(
                f"{vn_path}: statistics for {n_obs} observations, the model reads {expected}"
            )
    return AgentPolicy(
        model.policy,
        obs_rms,
        clip_obs,
        eps,
        name=str(card.get("name") or directory.name),
        tasks=(str(card["task"]),),
        residual=card.get("residual"),
        card=card,
        path=directory,
    )
