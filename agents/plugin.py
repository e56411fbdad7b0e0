"""The agents as installed policies: the entry point ``agents`` of ``nh_envs.policies``.

:data:`plugin` lists the shipped agents (``agents/pretrained/``), loads an agent directory
given as a path, and runs ``nh-envs train`` and ``nh-envs sweep``. It needs torch and
stable-baselines3 (the ``rl`` extra); without them ``names()`` raises an ``ImportError`` naming
the install, and ``nh-envs list`` shows the agents as unavailable. :class:`AgentFactory` is the
picklable recipe the evaluator runs: the agent is loaded once per process and deep-copied per
episode.
"""

from __future__ import annotations

import copy
import importlib
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .load import load, shipped

__all__ = ["AgentFactory", "AgentsPlugin", "plugin"]

_RL_HINT = "pip install 'nh-envs[rl]'"
_CACHE: dict[str, Any] = {}  # source -> the loaded AgentPolicy, per process


def _missing(*modules: str) -> str | None:
    """The first of ``modules`` that cannot be imported (torch, stable-baselines3), or None."""
    for mod in modules:
        try:
            importlib.import_module(mod)
        except ImportError as exc:
            return exc.name or mod
    return None


def _require_rl() -> None:
    missing = _missing("torch", "stable_baselines3")
    if missing:
        raise ImportError(
            f"agents need torch and stable-baselines3 ({missing} is missing); "
            f"install them with: {_RL_HINT}"
        )


def _loaded(source: str) -> Any:
    if source not in _CACHE:
        _CACHE[source] = load(source)
    return _CACHE[source]


@dataclass(frozen=True)
class AgentFactory:
    """A policy factory (``nh_envs.evaluation.policy``) of a shipped agent or an agent path."""

    name: str
    source: str  # the shipped agent's name or the agent directory's absolute path
    observation_mode: str = "task"
    tasks: tuple[str, ...] | None = None
    kind = "agent"

    @classmethod
    def of(cls, name: str, source: str) -> AgentFactory:
        """Load the agent (cached) and read what it declares."""
        obj = _loaded(source)
        tasks = getattr(obj, "tasks", None)
        return cls(
            name,
            source,
            str(getattr(obj, "observation_mode", "task")),
            None if tasks is None else tuple(tasks),
        )

    def build(self, env: Any) -> Any:
        cached = _loaded(self.source)
        try:
            return copy.deepcopy(cached)
        except Exception:  # an unpicklable model: load a fresh one
            return load(self.source)


class AgentsPlugin:
    """The shipped agents by name, agent directories by path, ``nh-envs train`` and
    ``nh-envs sweep``."""

    details = False  # nh-envs list prints names only (describing an agent loads its model)

    def names(self) -> list[str]:
        _require_rl()
        return sorted(shipped())

    def get(self, name: str) -> AgentFactory:
        _require_rl()
        return AgentFactory.of(name, name)

    def load(self, path: str) -> AgentFactory | None:
        """An agent directory (or its model.zip / card.json); ``None`` for other paths."""
        p = Path(path)
        if not (p.is_dir() or p.name in ("model.zip", "card.json")):
            return None
        _require_rl()
        return AgentFactory.of(os.path.basename(os.path.normpath(path)), os.path.abspath(path))

    def train(self, argv: Sequence[str]) -> int:
        """``nh-envs train ARGV`` (:mod:`agents.cli`)."""
        missing = _missing("stable_baselines3", "torch")
        if missing:
            raise ImportError(
                f"nh-envs train needs torch and stable-baselines3 ({missing} is missing): "
                f"{_RL_HINT}"
            )
        from .cli import main_train

        return int(main_train(list(argv)) or 0)

    def sweep(self, config: str, *, out: str | None = None, resume: bool = False) -> int:
        """``nh-envs sweep CONFIG`` (:mod:`agents.sweep`; Ray is initialised by the caller)."""
        _require_rl()
        from .sweep import sweep_command

        return sweep_command(config, out=out, resume=resume)


plugin = AgentsPlugin()
