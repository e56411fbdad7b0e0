"""nh-envs' native vector env as a stable-baselines3 ``VecEnv``: ``NativeVecEnv(env_id, n)``.

:class:`~nh_envs.vector.NonholonomicVectorEnv` (``gym.make_vec(id, num_envs=n,
vectorization_mode="vector_entry_point")``) steps N robots in one batched call. SB3 expects its
own semantics; :class:`NativeVecEnv` presents the native env with them, as SB3's
``DummyVecEnv`` of ``Monitor``-wrapped single envs (``agents.training.envs.make_env_fn``) does:

* a finished sub-env is reset **in the same step** (the native env's ``SAME_STEP`` autoreset
  mode): the returned observation is the next episode's first, the last one (the native env's
  ``info["final_obs"]``) is ``info["terminal_observation"]``;
* ``info["TimeLimit.truncated"]`` = truncated and not terminated; ``dones`` = either;
* Monitor-style ``info["episode"] = {"r", "l", "t"}`` when an episode ends, and the Monitor's
  ``get_episode_rewards`` / ``get_episode_lengths`` / ``get_episode_times`` /
  ``get_total_steps`` through ``env_method`` (so ``env_is_wrapped(Monitor)`` is true);
* rewards as ``float32`` (DummyVecEnv's buffer), the lean infos of ``agents.training.envs.LeanInfo``
  (``position_error``, ``heading_error``, ``numerical_failure``; NaN errors on a numerical
  failure, as the single env reports them);
* ``seed(s)`` seeds sub-env ``i`` with ``s + i`` at the next ``reset()`` (DummyVecEnv's
  convention, and the native env's ``reset(seed=s)``), ``reset()`` returns the observations only.

On the same seeds and actions it gives what the DummyVecEnv gives (tests/test_vec_env.py):
to float rounding on the batched path (the same formulas on ``(N,)`` arrays), exactly with
``randomize=``, where the native env holds one single env per robot (its looped mode; a short
PPO run then trains the same network as through DummyVecEnv). The native env runs without its
``measurement`` infos (``measurement_info=False``). It does not render.
``shaping=(k, γ)`` adds ``agents.training.envs.DistanceShaping``'s potential-based term batched (before
the Monitor's bookkeeping, as in the single-env stack).

This module imports stable-baselines3.
"""

from __future__ import annotations

import time
from collections.abc import Iterable, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.envs.registration import load_env_creator
from gymnasium.vector import AutoresetMode
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices, VecEnvStepReturn

from nh_envs.validation import integer, real
from nh_envs.vector import NonholonomicVectorEnv

__all__ = ["NativeVecEnv", "MONITOR_METHODS"]

#: the ``Monitor`` methods ``env_method`` answers from the adapter's own bookkeeping
MONITOR_METHODS = (
    "get_episode_rewards",
    "get_episode_lengths",
    "get_episode_times",
    "get_total_steps",
)


class NativeVecEnv(VecEnv):
    """``n_envs`` robots of ``env_id`` in nh-envs' batched vector env, with SB3's semantics
    (module docstring). ``env_kwargs`` go to ``gym.make_vec``; ``seed``: the first reset's
    (sub-env ``i`` gets ``seed + i``); ``shaping``: ``(k [1/m], γ)`` of the potential-based
    distance shaping, or ``None``."""

    def __init__(
        self,
        env_id: str,
        n_envs: int,
        seed: int | None = None,
        *,
        shaping: tuple[float, float] | None = None,
        **env_kwargs: Any,
    ) -> None:
        import nh_envs  # noqa: F401  (registers the ids)

        n = integer("NativeVecEnv.n_envs", n_envs, lo=1)
        _check_native(env_id)
        for key in ("autoreset_mode", "measurement_info"):
            if key in env_kwargs:
                raise TypeError(
                    f"NativeVecEnv sets {key} itself (SB3's semantics: SAME_STEP, lean infos); "
                    f"got {key}={env_kwargs[key]!r}"
                )
        native = gym.make_vec(
            env_id,
            num_envs=n,
            vectorization_mode="vector_entry_point",
            autoreset_mode=AutoresetMode.SAME_STEP,
            measurement_info=False,  # the lean infos below never read them
            **env_kwargs,
        )
        assert isinstance(native.unwrapped, NonholonomicVectorEnv)
        self.native: NonholonomicVectorEnv = native.unwrapped
        self.env_id = env_id
        self.shaping: tuple[float, float] | None = None
        if shaping is not None:
            k, gamma = shaping
            self.shaping = (
                real("NativeVecEnv.shaping[0] (k)", k, unit="1/m"),
                real("NativeVecEnv.shaping[1] (gamma)", gamma, lo=0.0, hi=1.0),
            )
        self._phi = np.zeros(n)  # the shaping potential of each sub-env's current state
        super().__init__(n, self.native.single_observation_space, self.native.single_action_space)
        self._actions: np.ndarray | None = None
        self._started = False
        # the Monitor's bookkeeping, per sub-env
        self.t_start = time.time()
        self._ret = np.zeros(n)  # return of the running episode (float64, as Monitor sums)
        self._len = np.zeros(n, dtype=np.int64)
        self.episode_returns: list[list[float]] = [[] for _ in range(n)]
        self.episode_lengths: list[list[int]] = [[] for _ in range(n)]
        self.episode_times: list[list[float]] = [[] for _ in range(n)]
        self.total_steps = np.zeros(n, dtype=np.int64)
        if seed is not None:
            self.seed(seed)

    @property
    def looped(self) -> bool:
        """True when the native env steps one single env per robot (``randomize=``)."""
        return bool(self.native.looped)

    # -- reset and step -------------------------------------------------------------------
    def reset(self) -> np.ndarray:
        seeds = self._seeds
        seed: list[int | None] | None = None if all(s is None for s in seeds) else list(seeds)
        opts = [o for o in self._options if o]
        options = None
        if opts:
            if len(opts) != self.num_envs or any(o != opts[0] for o in opts):
                raise ValueError(
                    "NativeVecEnv.set_options: the native vector env resets every sub-env "
                    "with the same options; got different ones per sub-env"
                )
            options = dict(opts[0])
        obs, info = self.native.reset(seed=seed, options=options)
        self._reset_seeds()
        self._reset_options()
        self._started = True
        pos = np.asarray(info["position_error"], dtype=float)
        self.reset_infos = _lean_infos(pos, info["heading_error"], np.zeros(self.num_envs, bool))
        self._ret[:] = 0.0
        self._len[:] = 0
        if self.shaping is not None:
            self._phi = -self.shaping[0] * pos
        return np.asarray(obs, dtype=np.float32).copy()

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = actions

    def step_wait(self) -> VecEnvStepReturn:
        if not self._started or self._actions is None:
            raise RuntimeError("NativeVecEnv: call reset() and step_async() before step_wait()")
        obs, rew, term, trunc, info = self.native.step(self._actions)
        self._actions = None
        obs = np.asarray(obs, dtype=np.float32)
        term = np.asarray(term, dtype=bool)
        trunc = np.asarray(trunc, dtype=bool)
        dones = term | trunc
        failed = np.array(info["numerical_failure"], dtype=bool)
        pos = np.array(info["position_error"], dtype=float)
        head = np.array(info["heading_error"], dtype=float)
        rows = np.flatnonzero(dones)
        if rows.size:  # reset in this step: the info holds the next episode's first values
            new_pos, new_head = pos[rows], head[rows]
            final = info["final_info"]
            pos[rows] = final["position_error"][rows]
            head[rows] = final["heading_error"][rows]
            failed[rows] = final["numerical_failure"][rows]
        if np.count_nonzero(failed):  # the single env reports no errors on a failure
            pos = np.where(failed, np.nan, pos)
            head = np.where(failed, np.nan, head)
        rew = np.asarray(rew, dtype=np.float64)
        if self.shaping is not None:
            rew = self._shape(rew, term, pos)
        self._ret += rew
        self._len += 1
        self.total_steps += 1
        infos = _lean_infos(pos, head, failed, trunc & ~term)
        if rows.size:
            now = time.time() - self.t_start
            final_obs = info["final_obs"]
            for i in rows.tolist():
                infos[i]["terminal_observation"] = np.asarray(final_obs[i], dtype=np.float32)
                r, ln = float(self._ret[i]), int(self._len[i])
                infos[i]["episode"] = {"r": round(r, 6), "l": ln, "t": round(now, 6)}
                self.episode_returns[i].append(r)
                self.episode_lengths[i].append(ln)
                self.episode_times[i].append(now)
            self._ret[rows] = 0.0
            self._len[rows] = 0
            fresh = _lean_infos(new_pos, new_head, np.zeros(len(rows), bool))
            for j, i in enumerate(rows.tolist()):
                self.reset_infos[i] = fresh[j]
            if self.shaping is not None:
                self._phi[rows] = -self.shaping[0] * new_pos
        return obs, rew.astype(np.float32), dones, infos

    def _shape(self, rew: np.ndarray, term: np.ndarray, pos: np.ndarray) -> np.ndarray:
        """``agents.training.envs.DistanceShaping`` on ``(N,)`` arrays: r + γ Φ(s') − Φ(s) with
        Φ = −k ρ, Φ(terminal) = 0, nothing where ρ is not finite (a numerical failure)."""
        assert self.shaping is not None
        k, gamma = self.shaping
        ok = np.isfinite(pos)
        phi = np.where(term, 0.0, -k * pos)
        out = np.where(ok, rew + gamma * phi - self._phi, rew)
        self._phi = np.where(ok, phi, self._phi)
        return out

    # -- SB3's VecEnv interface -------------------------------------------------------------
    def close(self) -> None:
        self.native.close()

    def _targets(self, indices: VecEnvIndices) -> list[int]:
        return list(self._get_indices(indices))

    def _sub_env(self, i: int) -> Any:
        """Sub-env ``i`` in the looped mode; the shared template of the batched mode."""
        return self.native.envs[i] if self.looped else self.native.template

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        """The attribute of each sub-env (looped mode) or of the configuration every sub-env
        shares (batched mode: ``config``, ``task``, ``plant``, ``observation_names``, ...)."""
        return [getattr(self._sub_env(i), attr_name) for i in self._targets(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        if not self.looped:
            raise NotImplementedError(
                f"NativeVecEnv.set_attr({attr_name!r}): the batched native env shares one "
                "model between its sub-envs; use DummyVecEnv (vec_env: dummy) to change one"
            )
        for i in self._targets(indices):
            setattr(self.native.envs[i], attr_name, value)

    def env_method(
        self,
        method_name: str,
        *method_args: Any,
        indices: VecEnvIndices = None,
        **method_kwargs: Any,
    ) -> list[Any]:
        """The Monitor's methods (:data:`MONITOR_METHODS`) per sub-env, or a method of each
        sub-env (looped mode only)."""
        rows = self._targets(indices)
        if method_name in MONITOR_METHODS:
            if method_name == "get_total_steps":
                return [int(self.total_steps[i]) for i in rows]
            table: dict[str, list[Any]] = {
                "get_episode_rewards": self.episode_returns,
                "get_episode_lengths": self.episode_lengths,
                "get_episode_times": self.episode_times,
            }
            return [table[method_name][i] for i in rows]
        if not self.looped:
            raise NotImplementedError(
                f"NativeVecEnv.env_method({method_name!r}): the batched native env has no "
                f"per-robot env objects (only {', '.join(MONITOR_METHODS)}); use DummyVecEnv"
            )
        return [
            getattr(self.native.envs[i], method_name)(*method_args, **method_kwargs) for i in rows
        ]

    def env_is_wrapped(
        self, wrapper_class: type[gym.Wrapper[Any, Any, Any, Any]], indices: VecEnvIndices = None
    ) -> list[bool]:
        """True for SB3's ``Monitor`` (whose infos and statistics the adapter keeps)."""
        return [wrapper_class is Monitor for _ in self._targets(indices)]

    def get_images(self) -> Sequence[np.ndarray | None]:
        raise NotImplementedError(_NO_RENDER)

    def render(self, mode: str | None = None) -> np.ndarray | None:
        raise NotImplementedError(_NO_RENDER)


def _check_native(env_id: str) -> None:
    """A ``TypeError`` unless ``env_id``'s vector entry point is nh-envs' vector env."""
    entry = gym.spec(env_id).vector_entry_point
    made = load_env_creator(entry) if isinstance(entry, str) else entry
    if not (isinstance(made, type) and issubclass(made, NonholonomicVectorEnv)):
        raise TypeError(
            f"NativeVecEnv needs an nh_envs id (its vector entry point is nh-envs' "
            f"NonholonomicVectorEnv), got {env_id!r} (vector entry point {entry!r})"
        )


_NO_RENDER = (
    "NativeVecEnv does not render (the native vector env has no renderer): render one env "
    "with gym.make(id, render_mode=...) or train with DummyVecEnv (vec_env: dummy)"
)


def _lean_infos(
    pos: Iterable[float], head: Iterable[float], failed: Any, timeouts: Any = None
) -> list[dict[str, Any]]:
    """The per-env infos of ``agents.training.envs.LeanInfo`` from ``(N,)`` arrays (Python scalars),
    with SB3's ``"TimeLimit.truncated"`` if ``timeouts`` (a step's) are given."""
    cols = (
        np.asarray(pos, dtype=float).tolist(),
        np.asarray(head, dtype=float).tolist(),
        np.asarray(failed, dtype=bool).tolist(),
    )
    if timeouts is None:
        return [
            {"position_error": p, "heading_error": h, "numerical_failure": f}
            for p, h, f in zip(*cols)
        ]
    return [
        {"position_error": p, "heading_error": h, "numerical_failure": f, "TimeLimit.truncated": t}
        for p, h, f, t in zip(*cols, np.asarray(timeouts, dtype=bool).tolist())
    ]
