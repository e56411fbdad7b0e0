"""The baseline policy protocol (SB3's ``predict``) and the one registry of baselines.

Every classical controller of nh-envs is a :class:`Baseline`:

* ``predict(observation, state=None, episode_start=None, deterministic=True)`` is SB3's
  predictor signature, so ``stable_baselines3.common.evaluation.evaluate_policy`` and
  ``nh_envs.evaluation.evaluate`` run a controller unchanged;
* it reads batched ``"measurement"`` observations ``(n_envs, obs_dim)`` (a 1-D observation is a
  batch of one) and decodes them by the env's ``observation_names``;
* it keeps one internal state per env (adaptive estimates, NN weights, integrators, filters)
  and resets row ``i`` where ``episode_start[i]`` is true;
* it returns the env's normalised action ``τ / τ_max`` clipped to ``[−1, 1]``, the same
  saturation an agent gets.

``make_baseline(name, env=None, nominal=None, **gains)`` builds one from :data:`BASELINES`,
which the :func:`register_baseline` decorator fills and which refuses duplicate names.
``nominal`` is the :class:`~nh_envs.params.RobotParams` the controller believes: by default the
env's *nominal* robot, never the plant's perturbed truth.
"""

from __future__ import annotations

import dataclasses
import warnings
from collections.abc import Callable, Sequence
from typing import Any, ClassVar, TypeVar

import numpy as np

from nh_envs.errors import NotApplicableError as _NotApplicable
from nh_envs.params import RobotParams, get_robot

__all__ = [
    "Baseline",
    "BASELINES",
    "register_baseline",
    "make_baseline",
    "env_attr",
    "NotApplicableError",
]


class NotApplicableError(_NotApplicable):
    """The baseline cannot run this env (wrong task or observation mode)."""


def env_attr(env: Any, name: str) -> Any:
    """Read an attribute of the underlying NonholonomicEnv from a gym env, a Gymnasium vector
    env or an SB3 VecEnv."""
    if hasattr(env, "get_attr") and not hasattr(env, "unwrapped"):  # SB3 VecEnv
        return env.get_attr(name)[0]
    if hasattr(env, "get_attr") and hasattr(env, "env_method"):  # SB3 VecEnv wrappers
        return env.get_attr(name)[0]
    base = getattr(env, "unwrapped", env)
    if hasattr(base, name):
        return getattr(base, name)
    # Gymnasium vector envs: the native one exposes attributes; Sync/Async expose get_attr
    if hasattr(env, "get_attr"):
        return env.get_attr(name)[0]
    raise AttributeError(f"{type(env).__name__} has no attribute {name!r}")


class Baseline:
    """Base class: decoding, per-env state, saturation. Subclasses implement :meth:`act`."""

    #: registry name, set by :func:`register_baseline`
    name: ClassVar[str] = ""
    #: the observation mode the policy reads (the evaluator builds envs in this mode)
    observation_mode: ClassVar[str] = "measurement"
    #: the tasks it can run (others are "not applicable")
    tasks: ClassVar[tuple[str, ...]] = ("tracking",)
    #: the frozen gains dataclass of the law (defaults: the paper's values)
    Gains: ClassVar[type] = type(None)

    def __init__(
        self,
        env: Any = None,
        nominal: RobotParams | str | None = None,
        *,
        observation_names: Sequence[str] | None = None,
        dt: float | None = None,
        task: str | None = None,
        oracle: bool = False,
        seed: int = 0,
        **gains: Any,
    ) -> None:
        if oracle and not getattr(self, "supports_oracle", False):
            raise TypeError(f"baseline {self.name!r} has no oracle mode (backstepping does)")
        if env is not None:
            mode = env_attr(env, "observation_mode")
            if mode != self.observation_mode:
                raise NotApplicableError(
                    f"baseline {self.name!r} reads the {self.observation_mode!r} observation, "
                    f"but the env was built with observation={mode!r}; "
                    f"make the env with observation={self.observation_mode!r}"
                )
            observation_names = env_attr(env, "observation_names")
            cfg = env_attr(env, "config")
            dt = cfg.dt if dt is None else dt
            task = cfg.task if task is None else task
            if nominal is None:
                nominal = env_attr(env, "true_robot" if oracle else "nominal_robot")
        if observation_names is None or dt is None or nominal is None:
            raise ValueError(
                f"baseline {self.name!r} needs an env, or observation_names, dt and nominal"
            )
        if task is not None and task not in self.tasks:
            raise NotApplicableError(
                f"baseline {self.name!r} runs the task(s) {list(self.tasks)}, not {task!r}"
            )
        self.task = task
        self.nominal: RobotParams = get_robot(nominal)
        self.oracle = bool(oracle)
        self.observation_names = tuple(observation_names)
        self._index = {n: i for i, n in enumerate(self.observation_names)}
        self.dt = float(dt)
        self.seed = int(seed)
        self.gains = self._make_gains(gains)
        self._state: dict[str, np.ndarray] | None = None
        self._n = 0
        #: rows whose law produced a non-finite torque this episode (zero torque was sent)
        self.diverged = np.zeros(0, dtype=bool)

    # -- gains --------------------------------------------------------------------------
    def _make_gains(self, gains: dict[str, Any]) -> Any:
        if self.Gains is type(None):
            if gains:
                raise TypeError(f"baseline {self.name!r} takes no gains, got {sorted(gains)}")
            return None
        names = {f.name for f in dataclasses.fields(self.Gains)}
        unknown = sorted(set(gains) - names)
        if unknown:
            raise TypeError(
                f"baseline {self.name!r} got unknown gain(s) {unknown}; valid: {sorted(names)}"
            )
        return self.Gains(**gains)

    # -- decoding -------------------------------------------------------------------------
    def col(self, obs: np.ndarray, name: str) -> np.ndarray:
        """Column ``name`` of a batched observation."""
        try:
            return obs[:, self._index[name]].astype(float)
        except KeyError:
            raise KeyError(
                f"baseline {self.name!r} needs the observation field {name!r}, which this env "
                f"does not publish"
            ) from None

    # -- per-env internal state -------------------------------------------------------------
    def initial_state(self, n: int) -> dict[str, np.ndarray]:
        """Fresh internal state for ``n`` envs (override; arrays with leading dim ``n``)."""
        return {}

    def reset(self, rows: np.ndarray | None = None) -> None:
        """Reset the internal state of ``rows`` (all by default)."""
        if self._state is None or rows is None:
            self._state = self.initial_state(self._n) if self._n else None
            return
        fresh = self.initial_state(self._n)
        for k, v in fresh.items():
            self._state[k][rows] = v[rows]

    # -- the SB3 protocol -------------------------------------------------------------------
    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        obs = np.asarray(observation, dtype=float)
        single = obs.ndim == 1
        if single:
            obs = obs[None, :]
        if obs.shape[1] != len(self.observation_names):
            raise ValueError(
                f"baseline {self.name!r} expects observations of length "
                f"{len(self.observation_names)} (the env's measurement), got {obs.shape[1]}"
            )
        n = obs.shape[0]
        if self._state is None or n != self._n:
            self._n = n
            self._state = self.initial_state(n)
            self.diverged = np.zeros(n, dtype=bool)
        elif episode_start is not None:
            rows = np.flatnonzero(np.asarray(episode_start, dtype=bool).reshape(-1))
            if rows.size:
                self.reset(rows)
                self.diverged[rows] = False
        torque = self.act(obs, self._state)
        bad = ~np.all(np.isfinite(torque), axis=1)
        if bad.any():
            # a law that diverged numerically (e.g. adaptive weights under saturation) commands
            # zero torque on those rows instead of handing the env a NaN; it is reported
            rows = np.flatnonzero(bad)
            warnings.warn(
                f"baseline {self.name!r} produced non-finite torques in env rows "
                f"{rows.tolist()}; commanding zero torque there",
                RuntimeWarning,
                stacklevel=2,
            )
            self.diverged[rows] = True
            torque = np.where(bad[:, None], 0.0, torque)
        action = np.clip(torque / self.nominal.torque_limit, -1.0, 1.0).astype(np.float32)
        return (action[0] if single else action), state

    def __call__(self, observation: np.ndarray) -> np.ndarray:
        return self.predict(observation)[0]

    def act(self, obs: np.ndarray, st: dict[str, np.ndarray]) -> np.ndarray:
        """The law: torques ``(n, 2)`` [N m] from observations ``(n, d)``; may update ``st``."""
        raise NotImplementedError


B = TypeVar("B", bound=type[Baseline])

#: name -> Baseline subclass
BASELINES: dict[str, type[Baseline]] = {}


def register_baseline(name: str) -> Callable[[B], B]:
    """Class decorator: add a baseline under ``name``; a duplicate raises ``ValueError``."""

    def deco(cls: B) -> B:
        if name in BASELINES:
            raise ValueError(
                f"baseline {name!r} is already registered (by {BASELINES[name].__module__})"
            )
        cls.name = name
        BASELINES[name] = cls
        return cls

    return deco


def make_baseline(
    name: str, env: Any = None, nominal: RobotParams | str | None = None, **gains: Any
) -> Baseline:
    """Build the baseline ``name`` for ``env`` (see the module docstring). The registry is
    full: importing this module imports the ``baselines`` package first, which imports every
    controller module."""
    try:
        cls = BASELINES[name]
    except KeyError:
        raise ValueError(f"unknown baseline {name!r}; choose one of {sorted(BASELINES)}") from None
    return cls(env, nominal, **gains)
