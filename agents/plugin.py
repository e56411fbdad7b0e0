"""The agents as installed policies: the entry point ``agents`` of ``nh_envs.policies``.

:data:`plugin` lists the shipped agents (``agents/pretrained/``), loads an agent directory
given as a path (a pickle-based one only with ``trust_pickle=True``: :mod:`agents.files.legacy`),
runs ``nh-envs train``, ``nh-envs sweep`` and ``nh-envs export``. It needs torch and stable-baselines3 (the ``rl``
extra); without them ``names()`` raises an ``ImportError`` naming the install, and
``nh-envs list`` shows the agents as unavailable. :class:`AgentFactory` is the picklable recipe
the evaluator runs: the agent is loaded once per process and deep-copied per episode.
"""

from __future__ import annotations

import copy
import importlib
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .files.load import AGENT_FILES, PICKLE_SUFFIXES, load, seeds, shipped

__all__ = ["AgentFactory", "AgentsPlugin", "plugin"]

_RL_HINT = "pip install 'nh-envs[rl]'"
_CACHE: dict[tuple[str, bool], Any] = {}  # (source, trust_pickle) -> its AgentPolicy, per process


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


def _loaded(source: str, trust_pickle: bool = False) -> Any:
    key = (source, bool(trust_pickle))
    if key not in _CACHE:
        _CACHE[key] = load(source, trust_pickle=trust_pickle)
    return _CACHE[key]


@dataclass(frozen=True)
class AgentFactory:
    """A policy factory (``nh_envs.evaluation.policy``) of a shipped agent or an agent path."""

    name: str
    source: str  # the shipped agent's name or the agent directory's absolute path
    observation_mode: str = "task"
    tasks: tuple[str, ...] | None = None
    trust_pickle: bool = False  # a pickle-based agent may be loaded (agents.files.legacy)
    policy_name: str = ""  # a training seed's factory: the agent's name in the tables
    training_seed: int | None = None  # the training seed (card.json ``seed``)
    kind = "agent"

    @classmethod
    def of(cls, name: str, source: str, trust_pickle: bool = False) -> AgentFactory:
        """Load the agent (cached) and read what it declares."""
        obj = _loaded(source, trust_pickle)
        tasks = getattr(obj, "tasks", None)
        seed = getattr(obj, "card", {}).get("seed")
        return cls(
            name,
            source,
            str(getattr(obj, "observation_mode", "task")),
            None if tasks is None else tuple(tasks),
            bool(trust_pickle),
            training_seed=seed if isinstance(seed, int) and not isinstance(seed, bool) else None,
        )

    @property
    def fairness(self) -> dict[str, str]:
        """What the agent knows and what choosing it cost (``nh_envs.bench.fairness``), from
        its card: the task observation, the features, the residual's law, the CPU time."""
        card = _loaded(self.source, self.trust_pickle).card
        res = card.get("residual") or {}
        config = card.get("config") if isinstance(card.get("config"), dict) else {}
        feats = bool(config.get("features")) or bool(res)  # the residual env appends them too
        base = res.get("baseline")
        task = str(card.get("task", "tracking"))
        raw = [
            v.get("cpu_time_s") for v in (card.get("seeds") or {}).values() if isinstance(v, dict)
        ]
        cpu: list[float] = [float(c) for c in raw if isinstance(c, (int, float))] or (
            [float(card["cpu_time_s"])] if isinstance(card.get("cpu_time_s"), (int, float)) else []
        )
        tuning = (
            f"{sum(cpu) / 60:.0f} CPU-min training ({len(cpu)} seed(s) × "
            f"{sum(cpu) / len(cpu) / 60:.1f}); the config search on dev not counted"
            if cpu
            else "not recorded"
        )
        if task != "tracking":
            return {
                "nominal_model": "none (learned)",
                "measurement": f"{task} task observation",
                "feedforward": "none (a fixed target)",
                "history": "the previous action",
                "tuning": tuning,
                "tuned_on": str(card.get("tuned_on_split", "dev")),
            }
        return {
            "nominal_model": (
                f"its base law's ({base}) + nominal inverse dynamics feature"
                if base
                else ("nominal inverse dynamics (a feature)" if feats else "none (learned)")
            ),
            "measurement": "task observation (errors, ν, look-ahead)"
            + (f" + {base}'s torque" if base else ""),
            "feedforward": "v_r, ω_r, v̇_r, ω̇_r" + (", τ_ff" if feats else ""),
            "history": "the previous action"
            + (", leaky error integral" if feats else "")
            + (f", {base}'s state" if base else ""),
            "tuning": tuning,
            "tuned_on": str(card.get("tuned_on_split", "dev")),
        }

    def seed_factories(self) -> list[AgentFactory]:
        """One factory per shipped training seed, the median (shipped) seed first; the agent
        itself if it ships no seeds (nh_envs.bench.seeds)."""
        if self.source != self.name or self.name not in shipped():
            return [self]
        have = seeds(self.name)
        if not have:
            return [self]
        median = _loaded(self.source).card.get("shipped_seed")
        order = sorted(have, key=lambda k: (k != median, k))
        return [
            AgentFactory(
                f"{self.name}@{k}",
                str(have[k]),
                self.observation_mode,
                self.tasks,
                policy_name=self.name,
                training_seed=k,
            )
            for k in order
        ]

    def build(self, env: Any) -> Any:
        cached = _loaded(self.source, self.trust_pickle)
        try:
            return copy.deepcopy(cached)
        except Exception:  # an unpicklable model: load a fresh one
            return load(self.source, trust_pickle=self.trust_pickle)


class AgentsPlugin:
    """The shipped agents by name, agent directories by path, ``nh-envs train`` and
    ``nh-envs export`` and ``nh-envs sweep``."""

    details = False  # nh-envs list prints names only (describing an agent loads its model)

    def names(self) -> list[str]:
        _require_rl()
        return sorted(shipped())

    def get(self, name: str) -> AgentFactory:
        _require_rl()
        return AgentFactory.of(name, name)

    def training_seeds(self, name: str) -> list[int]:
        """The training seeds a shipped agent ships (``seeds/<k>/``); ``[]`` if only its
        median seed (``nh-envs list`` shows the count)."""
        return sorted(seeds(name))

    def load(self, path: str, trust_pickle: bool = False) -> AgentFactory | None:
        """An agent directory (or its card.json / model.safetensors); ``None`` for other paths.

        A pickle-based agent (SB3's model.zip, a .pkl, given as a file or in a directory) is
        refused with an :class:`agents.AgentLoadError` unless ``trust_pickle`` (unpickling
        runs any code the file holds).
        """
        p = Path(path)
        if not (p.is_dir() or p.name in AGENT_FILES or p.suffix.lower() in PICKLE_SUFFIXES):
            return None
        _require_rl()
        name = os.path.basename(os.path.normpath(path))
        return AgentFactory.of(name, os.path.abspath(path), trust_pickle)

    def export(
        self, src: str, out: str, overwrite: bool = False, env_id: str | None = None
    ) -> Path:
        """``nh-envs export SRC --out DIR``: a trusted SB3 model directory to the safe format
        (it UNPICKLES ``src``: :func:`agents.files.export.export`)."""
        _require_rl()
        from .files.export import export

        return export(src, out, overwrite=overwrite, env_id=env_id)

    def train(self, argv: Sequence[str]) -> int:
        """``nh-envs train ARGV`` (:mod:`agents.training.cli`)."""
        missing = _missing("stable_baselines3", "torch")
        if missing:
            raise ImportError(
                f"nh-envs train needs torch and stable-baselines3 ({missing} is missing): "
                f"{_RL_HINT}"
            )
        from .training.cli import main_train

        return int(main_train(list(argv)) or 0)

    def sweep(self, config: str, *, out: str | None = None, resume: bool = False) -> int:
        """``nh-envs sweep CONFIG`` (:mod:`agents.training.sweep`; Ray is initialised by the caller)."""
        _require_rl()
        from .training.sweep import sweep_command

        return sweep_command(config, out=out, resume=resume)


plugin = AgentsPlugin()
