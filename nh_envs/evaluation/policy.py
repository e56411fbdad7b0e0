"""What the evaluator runs: a *policy factory*, or a plain object with SB3's ``predict``.

A policy factory is a picklable recipe with

* ``name``: the policy's name in results and tables;
* ``observation_mode``: the observation the policy reads, ``"measurement"`` or ``"task"``;
* ``tasks``: the tasks it can run (a tuple of task names), or ``None`` for any;
* ``build(env)``: a fresh policy for one episode of ``env`` (an object with SB3's
  ``predict(observation, state, episode_start, deterministic)``); it raises
  :class:`~nh_envs.errors.NotApplicableError` if the policy cannot run ``env``.

The built policy may have ``wrap_env(env) -> env``: the evaluator runs the episode on the
wrapped env. Factories are pickled to the worker processes of ``n_jobs > 1``, so they hold
names and settings, not live models. :class:`ObjectPolicy` is the factory of a plain
``predict`` object: every episode runs a deep copy of it (the caller's object is never
mutated). :func:`as_factory` turns either into a checked factory.
"""

from __future__ import annotations

import copy
import os
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np

from ..validation import choice

__all__ = [
    "OBSERVATION_MODES",
    "PolicyFactory",
    "PredictPolicy",
    "ObjectPolicy",
    "as_factory",
    "applicable",
]

OBSERVATION_MODES = ("task", "measurement")


@runtime_checkable
class PolicyFactory(Protocol):
    """The protocol of a policy factory (module docstring)."""

    name: str
    observation_mode: str
    tasks: tuple[str, ...] | None

    def build(self, env: Any) -> Any: ...


class PredictPolicy:
    """SB3's ``predict(observation, state, episode_start, deterministic) -> (action, state)``
    over :meth:`predict_action`; ``state`` passes through unchanged (the policy keeps its own).
    The base of the baselines and of the trained agents."""

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        return self.predict_action(observation, episode_start, deterministic), state

    def predict_action(
        self, observation: np.ndarray, episode_start: np.ndarray | None, deterministic: bool
    ) -> np.ndarray:
        """The action of ``predict`` (a subclass's)."""
        raise NotImplementedError(f"{type(self).__name__} does not implement predict_action")


def _check_mode(name: str, mode: Any) -> str:
    return choice(f"observation_mode of policy {name!r}", mode, OBSERVATION_MODES)


@dataclass(frozen=True)
class ObjectPolicy:
    """The factory of an object with SB3's ``predict``: a deep copy of it per episode.

    ``observation_mode`` and ``tasks`` are read from the object (defaults ``"task"`` and any);
    ``name`` defaults to the object's ``name`` attribute, else its class name.
    """

    source: Any  # the policy object
    name: str = ""
    observation_mode: str = field(init=False)
    tasks: tuple[str, ...] | None = field(init=False)
    kind = "object"

    def __post_init__(self) -> None:
        obj = self.source
        name = self.name or str(getattr(obj, "name", "") or type(obj).__name__)
        if not callable(getattr(obj, "predict", None)):
            raise TypeError(
                f"policy {name!r} ({type(obj).__name__}) has no predict(observation, state, "
                "episode_start, deterministic) method (SB3's predict protocol)"
            )
        tasks = getattr(obj, "tasks", None)
        object.__setattr__(self, "name", name)
        object.__setattr__(
            self, "observation_mode", _check_mode(name, getattr(obj, "observation_mode", "task"))
        )
        object.__setattr__(self, "tasks", None if tasks is None else tuple(tasks))

    def build(self, env: Any) -> Any:
        return copy.deepcopy(self.source)


def as_factory(policy: Any) -> Any:
    """A checked policy factory from a factory or a ``predict`` object.

    A name or a path raises ``TypeError``: names are resolved by the bench layer
    (``nh_envs.bench.resolve_policy``, ``nh_envs.bench.evaluate``), which finds the installed
    policies.
    """
    if isinstance(policy, (str, os.PathLike)):
        raise TypeError(
            f"got the policy name {os.fspath(policy)!r}: nh_envs.evaluation runs a policy "
            "factory or an object with predict; resolve names and paths with "
            "nh_envs.bench.resolve_policy, or call nh_envs.bench.evaluate"
        )
    if callable(getattr(policy, "predict", None)) or not callable(getattr(policy, "build", None)):
        return ObjectPolicy(policy)
    name = getattr(policy, "name", None)
    if not isinstance(name, str) or not name:
        raise TypeError(f"policy factory {policy!r} has no name (a non-empty string)")
    _check_mode(name, getattr(policy, "observation_mode", None))
    tasks = getattr(policy, "tasks", None)
    if tasks is not None and not isinstance(tasks, tuple):
        raise TypeError(f"policy factory {name!r}: tasks must be a tuple or None, got {tasks!r}")
    return policy


def applicable(policy: Any, task: str) -> bool:
    """Whether the factory declares it can run ``task``."""
    return policy.tasks is None or task in policy.tasks
