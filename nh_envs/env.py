"""``NonholonomicEnv``: one Gymnasium env for every task and plant of nh-envs.

The configuration is parsed by :mod:`nh_envs.sim.config`, each reset draws an episode
(:mod:`nh_envs.sim.episode`), and each step runs the plant's scalar fast path and then the step
core (:mod:`nh_envs.sim.step`) that the vector env (:mod:`nh_envs.vector`) shares.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from .dynamics import make_plant
from .dynamics.bounds import state_bounds
from .dynamics.plant import Plant
from .params import RobotParams
from .references import check_feasible
from .sim.config import EnvConfig, build_config
from .sim.episode import Episode, new_episode
from .sim.kwargs import arguments_doc, split_kwargs
from .sim.measurement import MEASUREMENT_NAMES, MeasurementLayout
from .sim.step import (
    MATH_ERRORS,
    EpisodeConstants,
    EpisodeState,
    Snapshot,
    actuate,
    draw_noise,
    observe,
    refuse_start,
    representable,
    transition,
)
from .sim.tasks import Task, TrackingTask
from .validation import boolean, choice, real_array

__all__ = ["NonholonomicEnv", "EnvConfig", "MEASUREMENT_NAMES"]

_ACTION_NAMES = ("prev_action_R", "prev_action_L")
_F32 = np.dtype(np.float32)
_F64 = np.dtype(np.float64)


class NonholonomicEnv(gym.Env[np.ndarray, np.ndarray]):
    """A torque-driven differential-drive robot on a rigid, flexible (ε-slip) or pymunk plant.

        ## Description

        The robot's wheel torques drive the plant of docs/models.md (rigid: Fierro & Lewis
        (1997), eq. (11); flexible: the ε-slip model; pymunk: a rigid body with contacts). The id
        chooses the task: ``tracking`` of a time-indexed reference, ``path_following`` of a
        geometric path at a speed profile, or ``parking`` at a target pose
        (:mod:`nh_envs.sim.tasks` defines the errors). The nominal robot (``robot=``) is what
        controllers believe; ``friction``, ``mismatch`` and ``disturbance`` are properties of the
        true plant that the nominal model does not know.

        ## Action Space

        ``Box(-1, 1, (2,), float32)``: ``(τR, τL) / τ_max``, each wheel's torque as a fraction of
        the *nominal* limit, applied within the *true* limit (``mismatch={"torque_limit": f}``;
        :func:`nh_envs.sim.step.actuate`). An array-like of two real numbers; out-of-range entries
        are clipped, a non-finite one raises ``ValueError``, other types and shapes raise an error
        naming ``action``.

        ## Observation Space

        ``Box(-inf, inf, (d,), float32)``, its fields named by ``env.unwrapped.observation_names``:

        * ``observation="task"`` (default, for RL): invariant to where the robot stands: the
          robot-frame errors, ``ν``, ``ν_r``, ``ν̇_r``, three look-ahead points of the reference in
          the robot frame (0.25, 0.5, 1 s ahead) and the previous action.
        * ``observation="measurement"`` (for the classical controllers): the measurement vector
          (:data:`MEASUREMENT_NAMES`, then the task's extras). It carries the true slip velocities
          on the flexible plant: a controller that reads them must say so (they are privileged).

        ``info`` holds ``measurement`` (``time, pose, velocity, wheel_speeds, wheel_angles,
        torque`` [applied, N m], ``reference`` {``pose, velocity, acceleration, omega_ddot``},
        ``slip``), ``measurement_vector`` (named by ``measurement_names``, in either mode),
        ``position_error`` and ``heading_error`` (of the true state, for metrics),
        ``numerical_failure`` and, on the pymunk plant, ``collision``.

        ## Rewards

        ``r = w_g exp(−(ρ/σ)²) + w_s exp(−ρ/λ) + w_h exp(−(e_h/σ_h)²) [+ w_v exp(−((v − v*)/σ_v)²)]
        − 0.05 |a|²/2 − 0.1 |a − a_prev|²/2``, in ``[−0.45, 1]``, of the true state's distance
        ``ρ`` and heading error ``e_h`` (:func:`nh_envs.sim.tasks.tracking_reward`); 0 on a
        numerical failure.

        ## Starting State

        The task's start pose (the reference's at ``t = 0``, or around the parking target) plus a
        uniform offset of half-widths ``init_position`` [m] and ``init_heading`` [rad], or
        ``initial_pose``; the velocity ``initial_velocity``. ``reset(options={"pose": ...,
        "velocity": ...})`` overrides them. ``reset`` refuses a start outside the physical bounds
        of :mod:`nh_envs.dynamics.bounds`, or whose observation float32 cannot hold, naming it.

        ## Episode End

        * Truncation: at ``duration`` (``dt`` × steps, at most 1e4 s), or the path's end.
        * Termination: the robot lost the reference (``max_error``), a collision that terminates
          (``collision_terminates``), or a *numerical failure*: the plant raised a math error
          (domain, division by zero, overflow), the new state is not valid (not finite, or beyond
          :mod:`nh_envs.dynamics.bounds`: ``|x|, |y| ≤ 1e6 m``, speeds within 1e3 × the robot's
          top speed), or the observation would not be finite in float32. Then
          ``info["numerical_failure"]`` is True, the reward 0 and the observation the last valid
          one: an observation is never NaN or inf (:mod:`nh_envs.sim.step`; the vector env
          flags row by row with the same rule).

        ## Arguments

        Keyword arguments (:data:`nh_envs.sim.kwargs.ENV_KWARG_SPECS`; any other kwarg goes to
        the reference's factory, e.g. ``radius=``, ``speed=``, ``seed=``):

    {arguments}

        ## Version History

        * v0: initial release (rigid, flexible and pymunk plants; tracking, path following, parking).
    """

    __doc__ = __doc__.replace("{arguments}", arguments_doc())  # type: ignore[union-attr]

    metadata: dict[str, Any] = {"render_modes": ["human", "rgb_array"], "render_fps": 50}  # noqa: RUF012

    def __init__(self, task: str = "tracking", **kwargs: Any) -> None:
        kw, reference_kwargs = split_kwargs(kwargs)
        render_mode, collision_terminates = kw["render_mode"], kw["collision_terminates"]
        randomize = kw["randomize"]
        if render_mode is not None:
            choice("render_mode", render_mode, self.metadata["render_modes"])
        self.render_mode = render_mode
        self.config, self.task = build_config(task, kw, reference_kwargs)
        self._plant_key: tuple[str, tuple[tuple[str, Any], ...]] = (
            self.config.plant,
            self.config.plant_options,
        )
        self.plant: Plant = self._make_plant()
        self.collision_terminates = (
            task == "parking"
            if collision_terminates is None
            else boolean("collision_terminates", collision_terminates)
        )
        self.randomizer: Any = None  # a nh_envs.sim.randomization.Randomizer when randomize= is set
        self.randomize: dict[str, Any] | None = None
        if randomize is not None:
            from .sim.randomization import Randomizer

            self.randomizer = Randomizer.from_kwarg(randomize, self.config)
            #: the JSON form of ``randomize=`` (cards record it)
            self.randomize = self.randomizer.to_dict()
        self.nominal_robot: RobotParams = self.config.robot
        self.true_robot: RobotParams = self.config.true_robot()
        if isinstance(self.task, TrackingTask):  # an infeasible request warns (docs/models.md)
            check_feasible(self.task.reference, self.true_robot, duration=self.config.duration)

        #: the "measurement" vector's layout (``info["measurement"]`` is built from it)
        self.measurement_layout = MeasurementLayout(self.task.measurement_extras)
        #: the fields of ``info["measurement_vector"]`` (the "measurement" observation)
        self.measurement_names: tuple[str, ...] = self.measurement_layout.names
        names = self._observation_names(self.task)
        self.observation_names: tuple[str, ...] = names
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(len(names),), dtype=np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        self._episode: Episode | None = None
        self._info: dict[str, Any] | None = None
        self._renderer: Any = None
        self.trail: list[tuple[float, float]] = []

    # -- construction helpers --------------------------------------------------------
    def _make_plant(self) -> Plant:
        cfg = self.config
        name, options = self._plant_key
        opts = dict(options)
        if cfg.n_substeps is not None:
            opts["n_substeps"] = cfg.n_substeps
        try:
            return make_plant(name, **opts)
        except TypeError as exc:
            raise TypeError(f"{exc} (set by the env kwargs epsilon/grip/obstacles/arena)") from None

    def _observation_names(self, task: Task) -> tuple[str, ...]:
        if self.config.observation == "task":
            return (*task.observation_names, *_ACTION_NAMES)
        return self.measurement_layout.names

    @property
    def _has_collision(self) -> bool:
        return "collision" in self.plant.event_names

    @property
    def observation_mode(self) -> str:
        return self.config.observation

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["_renderer"] = None  # pygame surfaces do not pickle; rebuilt on demand
        state["plant"] = None  # a plant may hold an engine (pymunk): rebuilt on unpickle
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self.plant = self._make_plant()

    # -- Gymnasium API ------------------------------------------------------------
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        rng = self.np_random
        task, draw = self.task, None
        if self.randomizer is not None:
            draw = self.randomizer.sample(rng, self.task)
            task = self.task = draw.task
            key = draw.plant_key(self.config)
            if key != self._plant_key:  # rebuild only on a change (plants are cheap to build)
                self._plant_key = key
                self.plant = self._make_plant()
        ep = new_episode(self.config, task, rng, options, draw)
        self._episode = ep
        self.nominal_robot, self.true_robot = ep.nominal, ep.robot
        #: what stays fixed during this episode (task, config, true robot, bounds, ...)
        self.constants = EpisodeConstants(
            task,
            self.config,
            ep.robot,
            ep.nominal.torque_limit,
            state_bounds(ep.robot),  # a valid state of this episode's robot (dynamics.bounds)
            ep.disturbance,
            self.collision_terminates,
        )
        states, events = self.plant.initial_state(
            np.array([ep.pose]), np.array([ep.velocity]), ep.robot
        )
        #: what changes from step to step (time, step index, plant state, task memory, ...)
        self.episode_state = EpisodeState(
            0.0,
            0,
            self.plant.named(float(c) for c in states[0]),
            task.new_memory(ep.pose[0], ep.pose[1]),
            (0.0, 0.0),
            (0.0, 0.0),
        )
        collision = bool(events["collision"][0]) if self._has_collision else None
        self.trail = [(ep.pose[0], ep.pose[1])]
        cols, mvec, errors = observe(
            self.constants, self._snapshot(), self._noise(), (0.0, 0.0), math
        )
        if not representable(cols, mvec):
            refuse_start(f": {cols!r}")
        obs, info = self._finish(cols, mvec, errors, collision)
        self._last_obs = obs
        if self.render_mode == "human":
            self.render()
        return obs, info

    def _check_action(self, action: Any) -> tuple[float, float]:
        if (
            type(action) is np.ndarray
            and action.shape == (2,)
            and (action.dtype is _F32 or action.dtype is _F64)
        ):  # the common case, fast
            a0, a1 = float(action[0]), float(action[1])
            if math.isfinite(a0) and math.isfinite(a1):
                return min(max(a0, -1.0), 1.0), min(max(a1, -1.0), 1.0)
        a = real_array(
            "action", action, (2,), what="(2 entries: τR, τL fractions of the torque limit)"
        )
        return min(max(float(a[0]), -1.0), 1.0), min(max(float(a[1]), -1.0), 1.0)

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self._episode is None:
            raise RuntimeError("call reset() before step()")
        a = self._check_action(action)
        consts, st = self.constants, self.episode_state
        torque, dist = actuate(consts, st, a, math)
        k = st.k + 1
        try:
            s_new, events = self.plant.advance_scalar(
                st.plant, torque, dist, consts.robot, consts.config.dt
            )
        except MATH_ERRORS:  # a math domain error, a division by zero or an overflow
            return self._failure(st._replace(k=k, prev_action=a))
        if not self.plant.is_valid_scalar(s_new, consts.robot, consts.bounds):
            return self._failure(st._replace(k=k, prev_action=a))
        prev = st.prev_action
        st = self.episode_state = EpisodeState(k * consts.config.dt, k, s_new, st.mem, a, torque)
        collision = bool(events["collision"]) if self._has_collision else None
        try:
            cols, reward, terminated, truncated, mvec, errors = transition(
                consts,
                self._snapshot(),
                self._noise(),
                k,
                (a, prev),
                collision,
                m=math,
            )
        except MATH_ERRORS:
            return self._failure(st)
        if not representable(cols, mvec):  # the float32 observation would overflow
            return self._failure(st)
        obs, info = self._finish(cols, mvec, errors, collision)
        self._last_obs = obs
        if self.render_mode is not None:
            self.trail.append((s_new[0], s_new[1]))
            if self.render_mode == "human":
                self.render()
        return obs, reward, terminated, truncated, info

    def _failure(self, state: EpisodeState) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """A numerical failure (:mod:`nh_envs.dynamics.bounds`): the episode ends in
        ``state``, the last valid observation is returned with reward 0 and
        ``info["numerical_failure"]``."""
        self.episode_state = state
        info = {"numerical_failure": True, "position_error": math.nan, "heading_error": math.nan}
        return self._last_obs.copy(), 0.0, True, False, info

    def _noise(self) -> list[float] | None:
        """This observation's measurement-noise draws (None without noise)."""
        return draw_noise(self.np_random) if self.config.noisy else None

    def _snapshot(self) -> Snapshot:
        """The current true state as the step core's components."""
        st = self.episode_state
        s = st.plant
        return Snapshot(
            st.t,
            (s[0], s[1], s[2]),
            self.plant.observe_scalar(s, self.constants.robot),
            (s[3], s[4]),
            st.torque,
            st.mem,
        )

    def _finish(
        self, cols: list[Any], mvec: list[Any], errors: Any, collision: bool | None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """The observation array and the info dict from the step core's output."""
        mobs = np.array(mvec, dtype=np.float32)
        obs = np.array(cols, dtype=np.float32) if self.config.observation == "task" else mobs
        info: dict[str, Any] = {
            "measurement": self.measurement_layout.info(mvec),
            "measurement_vector": mobs,
            "position_error": float(errors[0]),
            "heading_error": float(errors[1]),
            "numerical_failure": False,
        }
        if collision is not None:
            info["collision"] = collision
        self._info = info
        return obs, info

    # -- conveniences -----------------------------------------------------------------
    @property
    def state(self) -> tuple[float, ...]:
        """The plant's true state tuple (read-only view for renderers and tests)."""
        return self.episode_state.plant

    @property
    def last_info(self) -> dict[str, Any] | None:
        """The ``info`` of the last reset or step that observed a state (renderers read it)."""
        return self._info

    @property
    def time(self) -> float:
        return self.episode_state.t

    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode=...")
            return None
        if self._renderer is None:
            from .render import Renderer

            self._renderer = Renderer(self)
        return self._renderer.render(self.render_mode)

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
