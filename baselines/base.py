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
env's *nominal* robot, never the plant's perturbed truth. An env that is not an nh-envs env
(CartPole, Pendulum, anything without the nh-envs attributes ``observation_mode``,
``observation_names``, ``config``, ``nominal_robot``) raises :class:`NotApplicableError` naming
the env, and so does an nh-envs env of another task or observation mode. Gains are checked when
the gains dataclass is built (:mod:`nh_envs.validation`: a wrong type raises a ``TypeError``, a
wrong value a ``ValueError``, both naming ``Gains.field``).

Robustness (one behaviour for every baseline, implemented here once):

* **Invalid measurement: hold.** A row whose measurement has an entry that is non-finite or
  beyond :attr:`Baseline.measurement_limit` in magnitude (``1e9`` in SI units: no quantity a
  wheeled robot measures is that large, so it is a corrupted reading) is *held*: ``predict``
  returns that row's previous action (zero before its first valid measurement) and leaves that
  row's internal state exactly as it was; the law runs on the other rows only. The first held
  step of an episode emits one ``RuntimeWarning`` per row; ``held_steps[i]`` counts the held
  steps of row ``i``'s episode. This is what a real controller does with a dropped sample. On
  the next valid step, :attr:`Baseline.periods` tells the law how many control periods have
  passed since the row last ran (the EKF of :mod:`baselines.ekf_kanayama` predicts over them);
  the integrators simply miss the held periods.
* **Diverged law: zero torque.** A row where the law produces a non-finite torque or a
  non-finite new internal state (or, on the one-row scalar path, a ``math`` domain or range
  error) commands zero torque and keeps its previous internal state; it is flagged in
  ``diverged`` and warns once per episode. The laws run under ``np.errstate(all="ignore")``, so
  numpy's own floating-point warnings (or errors, under ``np.seterr(all="raise")``) never escape
  ``predict``: this warning replaces them.

So no non-finite number ever enters a controller's state (integrators, NN weights, EKF state and
covariance, adaptive estimates, filters), and ``predict`` always returns a finite action.
Contract for :meth:`Baseline.act`: it receives a private copy of the state of the rows it runs
(it may replace the arrays of ``st`` or write into them); the base class commits them only
where the result is finite.
"""

from __future__ import annotations

import dataclasses
import warnings
from collections.abc import Callable, Sequence
from typing import Any, ClassVar, TypeVar

import numpy as np

from nh_envs.errors import NotApplicableError as _NotApplicable
from nh_envs.evaluation.policy import PredictPolicy
from nh_envs.params import RobotParams, get_robot
from nh_envs.validation import boolean, integer, positive

__all__ = [
    "Baseline",
    "BASELINES",
    "register_baseline",
    "make_baseline",
    "env_attr",
    "env_label",
    "NotApplicableError",
]

_NO_ROWS = np.zeros(0, dtype=int)
_HELD = (
    "received a measurement with a non-finite entry or one beyond ±{limit:g}; holding the "
    "row's last action and its internal state"
)
_DIVERGED = (
    "produced a non-finite torque or internal state; commanding zero torque there and keeping "
    "the row's internal state"
)

#: the attributes of an nh-envs env a baseline reads (their absence: not an nh-envs env)
_NH_ENV_ATTRS = ("observation_mode", "observation_names", "config", "nominal_robot")


class NotApplicableError(_NotApplicable):
    """The baseline cannot run this env (not an nh-envs env, wrong task or observation mode)."""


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


def env_label(env: Any) -> str:
    """A name for ``env`` in messages: its registered id and class, e.g. ``'CartPole-v1'
    (CartPoleEnv)``, or the class alone."""
    try:
        spec = env_attr(env, "spec")
    except Exception:  # noqa: BLE001  (any env: a label must never fail)
        spec = None
    cls = type(getattr(env, "unwrapped", env)).__name__
    env_id = getattr(spec, "id", None)
    return f"{env_id!r} ({cls})" if env_id else cls


def _is_math_error(exc: BaseException) -> bool:
    """An arithmetic error of the ``math`` scalar path (``math.sin(inf)``, ``x / 0.0``)."""
    return isinstance(exc, ArithmeticError) or str(exc) in ("math domain error", "math range error")


def _as_observation(name: str, observation: Any) -> np.ndarray:
    """``observation`` as a float array, or a ``TypeError`` naming it and what it must be."""
    arr = np.asarray(observation)
    if arr.dtype.kind not in "biuf":  # strings, objects, complex, datetimes: not a measurement
        raise TypeError(
            f"baseline {name!r}: observation must be a real numeric array (the env's "
            f"measurement, shape (obs_dim,) or (n_envs, obs_dim)), got dtype {arr.dtype}"
        )
    return arr.astype(float, copy=False)


class Baseline(PredictPolicy):
    """Base class: decoding, per-env state, saturation, robustness (module docstring).
    Subclasses implement :meth:`act`."""

    #: registry name, set by :func:`register_baseline`
    name: ClassVar[str] = ""
    #: the observation mode the policy reads (the evaluator builds envs in this mode)
    observation_mode: ClassVar[str] = "measurement"
    #: the tasks it can run (others are "not applicable")
    tasks: ClassVar[tuple[str, ...]] = ("tracking",)
    #: the frozen gains dataclass of the law (defaults: the paper's values)
    Gains: ClassVar[type] = type(None)
    #: a measurement entry beyond this magnitude is a corrupted reading: the row is held
    #: (module docstring) [SI units]
    measurement_limit: ClassVar[float] = 1e9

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
        oracle = boolean("oracle", oracle)
        if oracle and not getattr(self, "supports_oracle", False):
            raise TypeError(f"baseline {self.name!r} has no oracle mode (backstepping does)")
        if env is not None:
            self._check_nh_env(env)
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
        self.oracle = oracle
        self.observation_names = tuple(observation_names)
        self._index = {n: i for i, n in enumerate(self.observation_names)}
        self.dt = positive("dt", dt, unit="s")
        self.seed = integer("seed", seed)
        self.gains = self._make_gains(gains)
        self._state: dict[str, np.ndarray] | None = None
        self._n = 0
        self._held = np.zeros((0, 2), dtype=np.float32)  # the last action of each row
        self._warned = np.zeros((0, 2), dtype=bool)  # [held, diverged] warned this episode
        #: rows whose law produced a non-finite result this episode (zero torque was sent)
        self.diverged = np.zeros(0, dtype=bool)
        #: per row, the steps of this episode held on an invalid measurement
        self.held_steps = np.zeros(0, dtype=int)
        self._since = np.ones(0)  # control periods since each row's last committed step
        #: during :meth:`act`: the control periods since each of its rows last ran (1.0 unless
        #: the row's measurements were held in between)
        self.periods = np.ones(0)

    def _check_nh_env(self, env: Any) -> None:
        """:class:`NotApplicableError` naming ``env`` if it is not an nh-envs env."""
        for attr in _NH_ENV_ATTRS:
            try:
                env_attr(env, attr)
            except AttributeError:
                raise NotApplicableError(
                    f"baseline {self.name!r} runs nh-envs envs only; the env {env_label(env)} "
                    f"is not one (it has no {attr!r}); make one with "
                    f"gym.make('nh_envs/...', observation={self.observation_mode!r})"
                ) from None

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

    def _start(self, n: int) -> None:
        """A fresh state and bookkeeping for a batch of ``n`` envs."""
        self._n = n
        self._state = self.initial_state(n)
        self._held = np.zeros((n, 2), dtype=np.float32)
        self._warned = np.zeros((n, 2), dtype=bool)
        self.diverged = np.zeros(n, dtype=bool)
        self.held_steps = np.zeros(n, dtype=int)
        self._since = np.ones(n)

    def reset(self, rows: np.ndarray | None = None) -> None:
        """Reset the internal state of ``rows`` (all by default): a new episode there."""
        if self._state is None or rows is None:
            if self._n:
                self._start(self._n)
            else:
                self._state = None
            return
        fresh = self.initial_state(self._n)
        for k, v in fresh.items():
            self._state[k][rows] = v[rows]
        self._held[rows] = 0.0
        self._warned[rows] = False
        self.diverged[rows] = False
        self.held_steps[rows] = 0
        self._since[rows] = 1.0

    # -- the SB3 protocol -------------------------------------------------------------------
    def predict_action(
        self, observation: np.ndarray, episode_start: np.ndarray | None, deterministic: bool
    ) -> np.ndarray:
        obs = _as_observation(self.name, observation)
        single = obs.ndim == 1
        if single:
            obs = obs[None, :]
        if obs.ndim != 2 or obs.shape[1] != len(self.observation_names):
            raise ValueError(
                f"baseline {self.name!r} expects observations of length "
                f"{len(self.observation_names)} (the env's measurement), got shape "
                f"{np.shape(observation)}"
            )
        n = obs.shape[0]
        if self._state is None or n != self._n:
            self._start(n)
        elif episode_start is not None:
            rows = np.flatnonzero(np.asarray(episode_start, dtype=bool).reshape(-1))
            if rows.size:
                self.reset(rows)
        if np.abs(obs).max() <= self.measurement_limit:  # NaN compares false
            action, failed = self._run(obs, None)
        else:
            valid = np.abs(obs).max(axis=1) <= self.measurement_limit
            held = np.flatnonzero(~valid)
            self.held_steps[held] += 1
            self._since[held] += 1.0
            self._warn(held, 0, _HELD.format(limit=self.measurement_limit))
            rows = np.flatnonzero(valid)
            action = self._held.copy()
            failed = _NO_ROWS
            if rows.size:
                action[rows], failed = self._run(obs[rows], rows)
        if failed.size:
            self.diverged[failed] = True
            self._warn(failed, 1, _DIVERGED)
        self._held = action
        out = action.copy()
        return out[0] if single else out

    def _run(self, obs: np.ndarray, rows: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
        """The law on ``rows`` (all when None): their actions and the env rows that diverged.

        The state of a row is committed only where its torque and its new state are finite.
        """
        old = self._state
        assert old is not None
        if rows is None:
            work = {k: v.copy() for k, v in old.items()}
        else:
            work = {k: v[rows] for k, v in old.items()}  # fancy indexing: a copy
        self.periods = self._since if rows is None else self._since[rows]
        try:
            with np.errstate(all="ignore"):
                torque = np.asarray(self.act(obs, work), dtype=float)
        except (ArithmeticError, ValueError) as exc:
            if not _is_math_error(exc):
                raise
            torque = np.full((obs.shape[0], 2), np.nan)  # the scalar path's math error
        if np.isfinite(torque).all() and all(np.isfinite(v).all() for v in work.values()):
            failed = _NO_ROWS  # the usual case
            if rows is None:
                self._state = work
                self._since = np.ones(self._n)
            else:
                for k, v in work.items():
                    old[k][rows] = v
                self._since[rows] = 1.0
        else:
            ok = np.all(np.isfinite(torque), axis=1)
            for v in work.values():
                ok &= np.all(np.isfinite(v.reshape(len(v), -1)), axis=1)
            env_rows = np.arange(self._n) if rows is None else rows
            for k, v in work.items():
                old[k][env_rows[ok]] = v[ok]
            self._since[env_rows[ok]] = 1.0
            self._since[env_rows[~ok]] += 1.0  # a diverged row's state stays a step behind
            torque = np.where(ok[:, None], torque, 0.0)
            failed = env_rows[~ok]
        action = np.clip(torque / self.nominal.torque_limit, -1.0, 1.0).astype(np.float32)
        return action, failed

    def _warn(self, rows: np.ndarray, kind: int, what: str) -> None:
        """One ``RuntimeWarning`` per episode and kind for the ``rows`` not warned yet."""
        new = rows[~self._warned[rows, kind]]
        if new.size:
            self._warned[new, kind] = True
            warnings.warn(
                f"baseline {self.name!r}: env row(s) {new.tolist()} {what} (warned once per "
                "episode)",
                RuntimeWarning,
                stacklevel=3,
            )

    def __call__(self, observation: np.ndarray) -> np.ndarray:
        return self.predict(observation)[0]

    def act(self, obs: np.ndarray, st: dict[str, np.ndarray]) -> np.ndarray:
        """The law: torques ``(n, 2)`` [N m] from observations ``(n, d)``; may update ``st``
        (a private copy: module docstring)."""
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
    if not isinstance(name, str):
        raise TypeError(
            f"make_baseline: name must be a baseline name (a str, one of {sorted(BASELINES)}), "
            f"got {type(name).__name__} {name!r}"
        )
    try:
        cls = BASELINES[name]
    except KeyError:
        raise ValueError(f"unknown baseline {name!r}; choose one of {sorted(BASELINES)}") from None
    return cls(env, nominal, **gains)
