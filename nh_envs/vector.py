"""A native batched ``VectorEnv``: N robots stepped by one call of the same dynamics.

``gym.make_vec("nh_envs/Tracking-v0", num_envs=N, vectorization_mode="vector_entry_point")``
builds it. It follows Gymnasium's three autoreset modes, as ``SyncVectorEnv`` does
(``autoreset_mode=``, :mod:`nh_envs.sim.autoreset`): ``NEXT_STEP`` (the default: the step after
an episode ends resets that sub-env, its action ignored, reward 0), ``SAME_STEP`` (the step that
ends it resets it; ``info["final_obs"]``, ``info["final_info"]``) and ``DISABLED``
(``reset(options={"reset_mask": mask})``). ``reset(seed=s)`` seeds sub-env ``i`` with ``s + i``,
as ``SyncVectorEnv`` does, so N single envs seeded ``s + i`` give the same rollouts, and the
infos have ``SyncVectorEnv``'s layout (a mask ``"_k"`` per key; tests/test_autoreset_modes.py).

The batched path runs the plant's batched ``step`` and the task's component functions with
``numpy`` on ``(N,)`` arrays: the formulas are those of the single env (:mod:`nh_envs.env`,
:mod:`nh_envs.sim.tasks`). With ``randomize=`` (a new robot and reference per episode and per
sub-env) the sub-envs no longer share one model, and the vector env steps N single envs in a
loop instead (same results, slower). At a small N numpy's per-call overhead is most of a step:
the tracking reference is looked up in a table of its samples at the step times
(:mod:`nh_envs.references.table`), the rigid plant integrates the stacked state, and
``measurement_info=False`` drops the measurement infos; the
numbers are those of the formulas, bit for bit (tests/test_vector_speedpath.py).

Numerical failures follow the single env's rule row by row (:mod:`nh_envs.sim.step`): a row whose
new state is not valid (:meth:`Plant.is_valid <nh_envs.dynamics.plant.Plant.is_valid>`) or
whose observation would overflow float32 is terminated with ``info["numerical_failure"]``,
reward 0, NaN errors and its last valid observation; the other rows step on.
"""

from __future__ import annotations

import copy
from typing import Any

import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from .dynamics.bounds import state_bounds
from .env import NonholonomicEnv
from .errors import UNEXPECTED_KWARG
from .references.table import TabulatedReference, tabulable
from .sim.autoreset import (
    final_infos,
    parse_autoreset_mode,
    put_rows,
    scatter_rows,
    split_reset_mask,
    stack_rows,
    take_rows,
    unmask,
    with_masks,
)
from .sim.episode import Episode, new_episode
from .sim.step import (
    MATH_ERRORS,
    EpisodeConstants,
    EpisodeState,
    Snapshot,
    actuate,
    draw_noise_rows,
    observe,
    refuse_start,
    representable_rows,
    transition,
)
from .sim.tasks import Task, TrackingTask
from .validation import boolean, integer, real_array

__all__ = ["NonholonomicVectorEnv", "VECTOR_KWARGS"]

#: the vector env's kwargs besides the single env's
VECTOR_KWARGS = ("num_envs", "autoreset_mode", "measurement_info")

#: what the info of a row whose step failed holds (the single env's failure info)
_FAILURE_KEYS = ("numerical_failure", "position_error", "heading_error")


def _any(rows: np.ndarray) -> bool:
    """``rows.any()`` of a bool array, in one cheap call (no ufunc reduction)."""
    return bool(np.count_nonzero(rows))


def _all(rows: np.ndarray) -> bool:
    """``rows.all()`` of a 1-d bool array, in one cheap call."""
    return bool(np.count_nonzero(rows) == rows.shape[0])


def _columns(cols: list[Any], n: int) -> np.ndarray:
    """``(n, len(cols))`` float array from columns that are ``(n,)`` arrays or scalars."""
    try:  # all (n,) arrays: one copy (a scalar among them makes numpy refuse the list)
        block = np.array(cols, dtype=float)
    except ValueError:
        block = None
    if block is not None and block.shape == (len(cols), n):
        return np.ascontiguousarray(block.T)
    out = np.empty((n, len(cols)))
    for j, c in enumerate(cols):
        out[:, j] = c
    return out


class NonholonomicVectorEnv(VectorEnv):
    """N :class:`~nh_envs.env.NonholonomicEnv` robots in one batched simulation.

    ``num_envs``; ``autoreset_mode``: a :class:`gymnasium.vector.AutoresetMode` or its name
    (``"next_step"``, ``"same_step"``, ``"disabled"``), the attribute :attr:`autoreset_mode`
    and ``metadata["autoreset_mode"]``; ``measurement_info``: whether the infos carry
    ``"measurement"`` and ``"measurement_vector"``; every other kwarg is the single env's.
    """

    metadata: dict[str, Any] = {
        "render_modes": [],
        "autoreset_mode": AutoresetMode.NEXT_STEP,
    }

    def __init__(
        self,
        num_envs: int = 1,
        task: str = "tracking",
        *,
        autoreset_mode: str | AutoresetMode = AutoresetMode.NEXT_STEP,
        measurement_info: bool = True,
        **kwargs: Any,
    ) -> None:
        integer("num_envs", num_envs, lo=1)
        #: Gymnasium's autoreset mode (:mod:`nh_envs.sim.autoreset`); ``metadata`` follows it
        self.autoreset_mode: AutoresetMode = parse_autoreset_mode(autoreset_mode)
        self.metadata = {**type(self).metadata, "autoreset_mode": self.autoreset_mode}
        if kwargs.get("render_mode") is not None:
            raise ValueError("the native vector env does not render; use gym.make for one env")
        self.num_envs = int(num_envs)
        try:
            self._template = NonholonomicEnv(task, **kwargs)
        except TypeError as exc:  # an unknown kwarg: name the vector env's own kwargs too
            if UNEXPECTED_KWARG not in str(exc):
                raise
            raise TypeError(f"{exc}; the vector env's own kwargs {list(VECTOR_KWARGS)}") from None
        self._kwargs = {"task": task, **kwargs}
        t = self._template
        self.config = t.config
        self.task = t.task
        self.plant = t.plant
        self.observation_names = t.observation_names
        self.measurement_names = t.measurement_names
        self._obs_dim = len(t.observation_names)
        self.single_observation_space = t.observation_space
        self.single_action_space = t.action_space
        self.observation_space = batch_space(t.observation_space, self.num_envs)
        self.action_space = batch_space(t.action_space, self.num_envs)
        self._looped = t.randomizer is not None
        self._no_dist = np.zeros((self.num_envs, 2))  # the disturbance of kind "none"
        self._no_dist.flags.writeable = False
        self._envs: list[NonholonomicEnv] = []
        if self._looped:
            self._envs = [NonholonomicEnv(task, **kwargs) for _ in range(self.num_envs)]
        self._rngs: list[np.random.Generator] = []
        self._started = False
        #: whether the ``step`` and ``reset`` infos carry ``"measurement"`` and
        #: ``"measurement_vector"`` (``measurement_info=``, True; a caller that drops them, as
        #: ``agents.NativeVecEnv`` does, turns them off: the same numbers, less work)
        self.measurement_info = boolean("measurement_info", measurement_info)
        # the task the batched step evaluates: a tracking task's reference tabulated at the
        # step times (nh_envs.references.table), the same numbers with fewer numpy calls
        self._step_task: Task = self.task
        self._ref_table: TabulatedReference | None = None
        task_ = self.task
        if (
            not self._looped
            and isinstance(task_, TrackingTask)
            and tabulable(task_.reference, self.config.max_steps)
        ):
            self._ref_table = TabulatedReference(
                task_.reference, self.config.dt, self.config.max_steps
            )
            fast = copy.copy(task_)
            fast.reference = self._ref_table  # type: ignore[assignment]
            self._step_task = fast

    @property
    def observation_mode(self) -> str:
        return self.config.observation

    @property
    def looped(self) -> bool:
        """Whether the sub-envs are stepped one by one (``randomize=``: each has its own
        robot and reference) instead of as one batch."""
        return self._looped

    @property
    def envs(self) -> tuple[NonholonomicEnv, ...]:
        """The single envs of the looped mode (empty when the batch is stepped as one)."""
        return tuple(self._envs)

    @property
    def template(self) -> NonholonomicEnv:
        """The single env that defines the batch: its config, task, spaces and robots."""
        return self._template

    @property
    def nominal_robot(self) -> Any:
        return self._template.nominal_robot

    @property
    def true_robot(self) -> Any:
        return self._template.true_robot

    # -- reset ------------------------------------------------------------------------
    def reset(
        self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset every sub-env (sub-env ``i`` seeded ``seed + i``), or with
        ``options={"reset_mask": mask}`` the masked ones only (:mod:`nh_envs.sim.autoreset`):
        the others keep their state and last observation, the info holds the masked rows."""
        mask, options = split_reset_mask(options, self.num_envs)
        seeds = self._seeds(seed)
        if mask is None:
            obs, info = self._reset_all(seed, seeds, options)
            if not self._looped:
                info["numerical_failure"] = np.zeros(self.num_envs, dtype=bool)
                info = with_masks(info, np.ones(self.num_envs, dtype=bool))
            return obs, info
        if not self._started:
            raise RuntimeError("call reset() without a reset_mask before resetting some rows")
        idx = np.flatnonzero(mask)
        _, rows = self._reset_rows_info(idx, [seeds[i] for i in idx.tolist()], options)
        return self._last_obs.copy(), scatter_rows(rows, idx, self.num_envs)

    def _seeds(self, seed: Any) -> list[int | None]:
        """The seed of each sub-env: ``seed + i`` of an integer, or a list of ``num_envs``."""
        n = self.num_envs
        if seed is None or isinstance(seed, (int, np.integer)):
            seeds: list[int | None] = (
                [None] * n if seed is None else [integer("seed", seed) + i for i in range(n)]
            )
        else:
            if not isinstance(seed, (list, tuple)) or len(seed) != n:
                raise ValueError(f"seed must be None, an integer or {n} seeds, got {seed!r}")
            seeds = [None if s is None else integer(f"seed[{i}]", s) for i, s in enumerate(seed)]
        return seeds

    def _reset_all(
        self, seed: Any, seeds: list[int | None], options: dict[str, Any] | None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset every sub-env: the first observations and the info (looped mode: masked)."""
        n = self.num_envs
        self._autoreset = np.zeros(n, dtype=bool)
        self._started = True
        self._collision: np.ndarray | None = None
        if self._looped:
            res = [e.reset(seed=s, options=options) for e, s in zip(self._envs, seeds)]
            self._last_obs = np.stack([o for o, _ in res])
            return self._last_obs.copy(), self._stack_infos([i for _, i in res])
        # each sub-env draws from its own generator, seeded as a single env's reset(seed=s + i)
        if seed is not None or len(self._rngs) != n:
            self._rngs = [seeding.np_random(s)[0] for s in seeds]
        t = self._template
        #: what stays fixed for the batch (the step core's task: tabulated when it can be)
        self.constants = EpisodeConstants(
            self._step_task,
            self.config,
            t.true_robot,
            t.nominal_robot.torque_limit,
            state_bounds(t.true_robot),
            self._disturbances,
            t.collision_terminates,
        )
        #: the batch's episode state: (N,) times and step indices, the (N, d) plant state, ...
        self.episode_state = EpisodeState(
            np.zeros(n),
            np.zeros(n, dtype=np.int64),
            np.zeros((n, self.plant.state_dim)),
            np.zeros(n),
            np.zeros((n, 2)),
            np.zeros((n, 2)),
        )
        self._episodes: list[Episode] = [None] * n  # type: ignore[list-item]
        self._last_obs = np.zeros((n, self._obs_dim), dtype=np.float32)
        self._reset_rows(np.arange(n), options)
        st = self.episode_state
        cols, mvec, errors = observe(
            self.constants,
            self._snapshot(),
            self._noise(),
            (st.prev_action[:, 0], st.prev_action[:, 1]),
            np,
        )
        with np.errstate(all="ignore"):
            obs64, mv = self._arrays(cols, mvec)
            self._check_reset_rows(representable_rows(obs64, mv), np.ones(n, dtype=bool))
        obs, info = self._finish(obs64, mv, errors)
        self._last_obs, self._last_obs64, self._last_mv = obs, obs64, mv
        return obs.copy(), info

    def reset_rows(self, rows: Any) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset the sub-envs ``rows`` now, each from its own generator as a single env's
        ``reset()`` would, and return their first observations ``(len(rows), d)`` and
        ``info`` (``position_error``, ``heading_error``). The other sub-envs are untouched:
        their states, generators and task memories are as they were. ``SAME_STEP`` resets
        the rows that end this way, and ``reset(options={"reset_mask": mask})`` the masked
        ones; the ``NEXT_STEP`` autoreset does not reset these rows again."""
        if not self._started:
            raise RuntimeError("call reset() before reset_rows()")
        idx = np.asarray(rows).reshape(-1)
        if idx.dtype.kind not in "iu" or (
            idx.size and (idx.min() < 0 or idx.max() >= self.num_envs)
        ):
            raise ValueError(f"rows must be sub-env indices in [0, {self.num_envs}), got {rows!r}")
        obs, info = self._reset_rows_info(idx, [None] * idx.size, None)
        return obs, {k: info[k] for k in ("position_error", "heading_error")}

    def _reset_rows_info(
        self, idx: np.ndarray, seeds: list[int | None], options: dict[str, Any] | None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset the rows ``idx`` (row ``idx[j]`` seeded ``seeds[j]``, or from its own
        generator): their first observations and infos (``len(idx)`` rows, with masks)."""
        self._autoreset[idx] = False
        if self._looped:
            res = [
                self._envs[i].reset(seed=s, options=options) for i, s in zip(idx.tolist(), seeds)
            ]
            obs = np.stack([o for o, _ in res]).astype(np.float32)
            self._last_obs[idx] = obs
            return obs, self._stack_infos([inf for _, inf in res])
        for i, s in zip(idx.tolist(), seeds):  # a seeded row: its generator anew
            if s is not None:
                self._rngs[i] = seeding.np_random(s)[0]
        keep = np.ones(self.num_envs, dtype=bool)
        keep[idx] = False
        mem = self.episode_state.mem.copy()
        self._reset_rows(idx, options)
        st = self.episode_state
        # only the reset rows draw their noise: the other rows' generators are untouched
        noise = draw_noise_rows(self._rngs, idx.tolist()) if self.config.noisy else None
        cols, mvec, errors = observe(
            self.constants,
            self._snapshot(),
            noise,
            (st.prev_action[:, 0], st.prev_action[:, 1]),
            np,
        )
        st.mem[keep] = mem[keep]  # observing the batch moved every row's task memory
        with np.errstate(all="ignore"):
            obs64, mv = self._arrays(cols, mvec)
            self._check_reset_rows(representable_rows(obs64, mv), ~keep)
        obs, info = self._finish(obs64, mv, errors)
        self._last_obs[idx] = obs[idx]
        self._last_obs64[idx] = obs64[idx]
        self._last_mv[idx] = mv[idx]
        info["numerical_failure"] = np.zeros(self.num_envs, dtype=bool)
        return obs[idx], with_masks(take_rows(info, idx), np.ones(idx.size, dtype=bool))

    def _reset_rows(self, rows: np.ndarray, options: dict[str, Any] | None = None) -> None:
        cfg = self.config
        robot = self._template.true_robot
        st = self.episode_state
        for i in rows:
            ep = new_episode(cfg, self.task, self._rngs[i], options)
            self._episodes[i] = ep
            mem = self.task.new_memory(ep.pose[0], ep.pose[1])
            st.mem[i] = mem[0] if mem else 0.0
        poses = np.array([self._episodes[i].pose for i in rows])
        vels = np.array([self._episodes[i].velocity for i in rows])
        states, events = self.plant.initial_state(poses, vels, robot)
        st.plant[rows] = states
        if "collision" in self.plant.event_names:  # the start overlap of each row set
            if self._collision is None:
                self._collision = np.zeros(self.num_envs, dtype=bool)
            self._collision[rows] = events["collision"]
        st.k[rows] = 0
        st.prev_action[rows] = 0.0
        st.torque[rows] = 0.0
        self.episode_state = st._replace(t=st.k * cfg.dt)

    def _disturbances(self, t: np.ndarray) -> np.ndarray:
        """The rows' disturbances ``(N, 2)`` at their times ``t`` (each episode its own)."""
        if self.config.disturbance.kind == "none":
            return self._no_dist
        return np.array(
            [
                ep.disturbance(float(ti)) if ep.disturbance is not None else (0.0, 0.0)
                for ep, ti in zip(self._episodes, t)
            ]
        )

    # -- step -------------------------------------------------------------------------
    def step(
        self, actions: Any
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """One step of every sub-env, with :attr:`autoreset_mode`'s resets."""
        if not self._started:
            raise RuntimeError("call reset() before step()")
        mode = self.autoreset_mode
        if mode is AutoresetMode.DISABLED and _any(self._autoreset):
            raise RuntimeError(
                f"sub-env(s) {np.flatnonzero(self._autoreset).tolist()} ended and were not "
                "reset (autoreset_mode=DISABLED): reset them with "
                "reset(options={'reset_mask': mask}) before the next step"
            )
        obs, rewards, terminated, truncated, info = self._step(actions)
        if not self._looped:
            failed = info["numerical_failure"]
            info = with_masks(info, np.ones(self.num_envs, dtype=bool))
            if _any(failed):  # as in the single env, a failed row reports only its errors
                unmask(info, [k for k in info if k[0] != "_" and k not in _FAILURE_KEYS], failed)
        if mode is AutoresetMode.SAME_STEP:
            done = terminated | truncated
            if _any(done):
                final = final_infos(obs, info, done)
                idx = np.flatnonzero(done)
                obs[idx], rows = self._reset_rows_info(idx, [None] * idx.size, None)
                put_rows(info, rows, idx)
                info.update(final)
        return obs, rewards, terminated, truncated, info

    def _step(
        self, actions: Any
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """The ``NEXT_STEP`` step (infos without masks in the batched mode): a row that
        ended at the last step is reset now (never in the other modes: none is pending)."""
        n = self.num_envs
        if isinstance(actions, np.ndarray) and actions.dtype.kind in "iuf":
            a = np.asarray(actions, dtype=float)
            if a.shape != (n, 2):
                raise ValueError(f"actions must have shape ({n}, 2), got {a.shape}")
            if not np.isfinite(a).all():
                bad = np.flatnonzero(~np.all(np.isfinite(a), axis=1)).tolist()
                raise ValueError(f"actions must be finite; non-finite rows {bad}")
        else:
            a = real_array("actions", actions, (n, 2), what="(τR, τL fractions, one row per env)")
        a = np.minimum(np.maximum(a, -1.0), 1.0)  # np.clip(a, -1, 1), without its wrapper
        if self._looped:
            return self._step_looped(a)

        consts, st = self.constants, self.episode_state
        resetting = self._autoreset
        active = ~resetting
        torque, dist = actuate(consts, st, a, np)
        with np.errstate(all="ignore"):  # a diverging row warns: it is flagged instead
            new_state, events, valid = self._step_plant(torque, dist)
        if "collision" in self.plant.event_names:
            self._collision = np.array(events["collision"], dtype=bool)
        failed = active & ~valid
        ok = active & valid
        pa = st.prev_action
        if _all(ok):  # the common case: whole-array updates, no boolean indexing
            st = st._replace(k=st.k + 1, plant=new_state, prev_action=a.copy(), torque=torque)
        else:
            st.plant[ok] = new_state[ok]
            st.k[active] += 1
            st.torque[ok] = torque[ok]
            kept = pa.copy()
            kept[active] = a[active]
            st = st._replace(prev_action=kept)
        self.episode_state = st._replace(t=st.k * consts.config.dt)
        if _any(resetting):
            self._reset_rows(np.flatnonzero(resetting))
        st = self.episode_state

        with np.errstate(all="ignore"):  # rows of a failed observation warn: they are flagged
            cols, rewards, lost, truncated, mvec, errors = transition(
                consts,
                self._snapshot(),
                self._noise(),
                st.k,
                ((a[:, 0], a[:, 1]), (pa[:, 0], pa[:, 1])),
                self._collision,
                m=np,
                obs_action=(st.prev_action[:, 0], st.prev_action[:, 1]),
            )
            obs64, mv = self._arrays(cols, mvec)
            rep = representable_rows(obs64, mv)
        if not _all(rep):
            self._check_reset_rows(rep, resetting)
            failed = failed | (ok & ~rep)
            ok = ok & rep
        any_failed = _any(failed)
        if any_failed:  # the failed rows keep their last valid observation
            obs64[failed] = self._last_obs64[failed]
            mv[failed] = self._last_mv[failed]
        obs, info = self._finish(obs64, mv, errors)
        if not _all(ok):
            rewards = np.where(ok, rewards, 0.0)
        terminated = (ok & lost) | failed
        truncated = active & ~terminated & truncated
        info["numerical_failure"] = failed
        if any_failed:
            info["position_error"][failed] = np.nan
            info["heading_error"][failed] = np.nan
        self._last_obs, self._last_obs64, self._last_mv = obs, obs64, mv
        self._autoreset = terminated | truncated
        return obs.copy(), rewards.astype(np.float64), terminated, truncated, info

    def _step_plant(
        self, torque: np.ndarray, dist: np.ndarray
    ) -> tuple[np.ndarray, Any, np.ndarray]:
        """The batched plant step, its events and the valid rows (:meth:`Plant.is_valid`).

        Called under ``np.errstate(all="ignore")``: NaN and inf of a diverging row are
        flagged, not warned about. If the batched step
        raises :data:`~nh_envs.sim.step.MATH_ERRORS` (a plant that runs Python floats per row),
        the rows are stepped one by one and a row that raises is invalid, as in the single env.
        """
        cfg, robot, state = self.config, self._template.true_robot, self.episode_state.plant
        try:
            new_state, events = self.plant.advance(state, torque, dist, robot, cfg.dt)
        except MATH_ERRORS:
            new_state, events, raised = self._step_rows(torque, dist)
            return (
                new_state,
                events,
                self.plant.is_valid(new_state, robot, self.constants.bounds) & ~raised,
            )
        return new_state, events, self.plant.is_valid(new_state, robot, self.constants.bounds)

    def _step_rows(
        self, torque: np.ndarray, dist: np.ndarray
    ) -> tuple[np.ndarray, dict[str, np.ndarray], np.ndarray]:
        cfg, robot, state = self.config, self._template.true_robot, self.episode_state.plant
        n = self.num_envs
        out = np.full_like(state, np.nan)
        raised = np.zeros(n, dtype=bool)
        events = {k: np.zeros(n, dtype=bool) for k in self.plant.event_names}
        for i in range(n):
            rows = slice(i, i + 1)
            try:
                row, ev = self.plant.advance(state[rows], torque[rows], dist[rows], robot, cfg.dt)
            except MATH_ERRORS:
                raised[i] = True
                continue
            out[i] = row[0]
            for k in events:
                events[k][i] = ev[k][0]
        return out, events, raised

    def _check_reset_rows(self, rep: np.ndarray, rows: np.ndarray) -> None:
        """A start observation that float32 cannot hold is refused, as in the single env."""
        bad = rows & ~rep
        if bad.any():
            refuse_start(f" in sub-env(s) {np.flatnonzero(bad).tolist()}")

    def _noise(self) -> list[np.ndarray] | None:
        """Every row's measurement-noise draws, as five ``(N,)`` columns (None without)."""
        return draw_noise_rows(self._rngs) if self.config.noisy else None

    def _snapshot(self) -> Snapshot:
        """The current true states as the step core's ``(N,)`` components."""
        st = self.episode_state
        s = st.plant
        pm = self.plant.observe(s, self._template.true_robot)
        vel, wheels, slip = pm["velocity"], pm["wheel_speeds"], pm["slip"]
        if self._ref_table is not None:
            self._ref_table.bind(st.t, st.k.copy())
        return Snapshot(
            st.t,
            (s[:, 0], s[:, 1], s[:, 2]),
            (vel[:, 0], vel[:, 1], wheels[:, 0], wheels[:, 1], slip[:, 0], slip[:, 1], slip[:, 2]),
            (s[:, 3], s[:, 4]),
            (st.torque[:, 0], st.torque[:, 1]),
            st.mem,
        )

    def _arrays(self, cols: list[Any], mvec: list[Any]) -> tuple[np.ndarray, np.ndarray]:
        """The ``(N, d)`` float64 observation and measurement vector from the core's columns
        (one array, the same object, in the "measurement" mode)."""
        n = self.num_envs
        mv = _columns(mvec, n)
        return (mv if self.config.observation == "measurement" else _columns(cols, n)), mv

    def _finish(
        self, obs64: np.ndarray, mv: np.ndarray, errors: Any
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """The ``(N, d)`` float32 observation and the batched info (see :meth:`_arrays`)."""
        obs = obs64.astype(np.float32)
        info: dict[str, Any] = {}
        if self.measurement_info:
            info["measurement"] = self._template.measurement_layout.info(mv)
            info["measurement_vector"] = mv.astype(np.float32)
        info["position_error"] = self._error_column(errors[0])
        info["heading_error"] = self._error_column(errors[1])
        if self._collision is not None:
            info["collision"] = self._collision.copy()
        return obs, info

    def _error_column(self, e: Any) -> np.ndarray:
        """A fresh ``(N,)`` float array of one error (an array or a scalar)."""
        if type(e) is np.ndarray and e.shape == (self.num_envs,) and e.dtype == np.float64:
            return e.copy()
        return _columns([e], self.num_envs)[:, 0]

    # -- the looped fallback (randomize=) -------------------------------------------------
    def _step_looped(
        self, a: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        n = self.num_envs
        obs = np.zeros((n, self._obs_dim), dtype=np.float32)
        rew = np.zeros(n)
        term = np.zeros(n, dtype=bool)
        trunc = np.zeros(n, dtype=bool)
        infos: list[dict[str, Any]] = []
        for i, env in enumerate(self._envs):
            if self._autoreset[i]:
                o, inf = env.reset()
            else:
                o, r, te, tr, inf = env.step(a[i])
                rew[i], term[i], trunc[i] = r, te, tr
            obs[i] = o
            infos.append(inf)
        self._autoreset = term | trunc
        self._last_obs = obs
        return obs.copy(), rew, term, trunc, self._stack_infos(infos)

    def _stack_infos(self, infos: list[dict[str, Any]]) -> dict[str, Any]:
        """The single envs' infos as one batched info with masks
        (:func:`~nh_envs.sim.autoreset.stack_rows`), without the measurement infos if
        :attr:`measurement_info` is False."""
        if not self.measurement_info:
            drop = ("measurement", "measurement_vector")
            infos = [{k: v for k, v in i.items() if k not in drop} for i in infos]
        return stack_rows(infos)

    def close_extras(self, **kwargs: Any) -> None:
        for e in self._envs:
            e.close()
