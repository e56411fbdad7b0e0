"""The baselines as installed policies: the entry point ``baselines`` of ``nh_envs.policies``.

``nh-envs list``, ``eval`` and ``bench`` find the baselines through :data:`plugin` (declared in
pyproject.toml); :class:`BaselineFactory` is the picklable recipe the evaluator runs: it builds
``make_baseline(name, env, **gains)`` for every episode, from the env's nominal robot and dt.
The plugin also loads a tuned gains file given as a path (``load``) and tells ``nh-envs tune``
each law's search space (:mod:`baselines.tuned`); a baseline whose optional engine is missing
(the MPCs without CasADi) is listed with its install hint (``BaselineFactory.unavailable``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from . import tuned
from .base import BASELINES, make_baseline

__all__ = ["BaselineFactory", "BaselinesPlugin", "plugin"]


@dataclass(frozen=True)
class BaselineFactory:
    """A policy factory (``nh_envs.evaluation.policy``) of the baseline ``name``."""

    name: str
    gains: tuple[tuple[str, Any], ...] = ()  # keyword arguments of the controller, sorted
    observation_mode: str = field(init=False)
    tasks: tuple[str, ...] | None = field(init=False)
    kind = "baseline"

    def __post_init__(self) -> None:
        if self.name not in BASELINES:  # importing baselines registered every controller
            raise ValueError(f"unknown baseline {self.name!r}; choose one of {sorted(BASELINES)}")
        cls = BASELINES[self.name]
        object.__setattr__(self, "observation_mode", str(cls.observation_mode))
        object.__setattr__(self, "tasks", tuple(cls.tasks))

    @property
    def source(self) -> str:
        return self.name

    @property
    def fairness(self) -> Any:
        """The baseline class's row of the fairness table (``nh_envs.bench.fairness``): a
        mapping or a function returning one; None lets the bench use its table of the papers'
        laws."""
        return getattr(BASELINES[self.name], "fairness", None)

    @property
    def unavailable(self) -> str:
        """Why the baseline cannot be built here (its install hint), or ``""``."""
        check = getattr(BASELINES[self.name], "availability", None)
        return "" if check is None else check()[1]

    def build(self, env: Any) -> Any:
        return make_baseline(self.name, env, **dict(self.gains))


class BaselinesPlugin:
    """``names()`` and ``get(name, **gains)`` of every registered baseline."""

    details = True  # nh-envs list prints each baseline's tasks and observation

    def names(self) -> list[str]:
        return sorted(BASELINES)

    def get(self, name: str, **gains: Any) -> BaselineFactory:
        return BaselineFactory(name, tuple(sorted(gains.items())))

    def load(self, path: str, trust_pickle: bool = False) -> tuned.TunedFactory | None:
        """A tuned gains file (``nh-envs tune``'s ``<name>.json``) as the policy
        ``<name>_tuned``, or ``None`` for any other path."""
        return tuned.load_gains_file(path)

    # -- nh-envs tune ------------------------------------------------------------------------
    def search_space(self, name: str) -> dict[str, tuple[float, float]]:
        return tuned.search_space(name)

    def gains_defaults(self, name: str) -> dict[str, Any]:
        return tuned.gains_defaults(name)

    def check_space(self, name: str, space: dict[str, tuple[float, float]]) -> None:
        tuned.check_space(name, space)


plugin = BaselinesPlugin()
