"""``NonholonomicEnv``: one Gymnasium env for every task and plant of nh-envs.

The configuration is parsed by :mod:`nh_envs.sim.config`, each reset draws an episode
(:mod:`nh_envs.sim.episode`), and each step runs the plant's scalar fast path and then the step
core (:mod:`nh_envs.sim.step`) that the vector env (:mod:`nh_envs.vector`) shares.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from .dynamics import make_plant
from .dynamics.bounds import state_bounds
from .dynamics.plant import Plant
from .dynamics.rigid import saturate_scalar
from .params import RobotParams
from .references import Path, Reference, TargetPose, check_feasible
from .sim.config import EnvConfig, build_config
from .sim.episode import Episode, new_episode
from .sim.measurement import MEASUREMENT_NAMES, MeasurementLayout
from .sim.step import MATH_ERRORS, Snapshot, observe, representable, transition
from .sim.tasks import Task, TrackingTask
from .validation import boolean, choice, real_array

__all__ = ["NonholonomicEnv", "EnvConfig", "MEASUREMENT_NAMES"]

_ACTION_NAMES = ("prev_action_R", "prev_action_L")
_F32 = np.dtype(np.float32)
_F64 = np.dtype(np.float64)


class NonholonomicEnv(gym.Env[np.ndarray, np.ndarray]):
    """A torque-driven differential-drive robot on a rigid, flexible (ε-slip) or pymunk plant.

    **Tasks** (chosen by the registered id): ``tracking`` of a time-indexed reference,
    ``path_following`` of a geometric path at a speed profile, and ``parking`` at a target pose
    (:mod:`nh_envs.sim.tasks` documents the errors and the reward).

    **Action**: ``Box(-1, 1, (2,))``, the fraction of each wheel's *nominal* torque limit
    ``(τR, τL)/τ_max`` (the plant saturates at the true limit, ``mismatch={"torque_limit": f}``):
    an array-like of two real numbers (bools, complex numbers, strings, objects and other shapes
    raise an error naming ``action``). Out-of-range entries are clipped; a non-finite one
    raises ``ValueError``.

    **Observation** (``observation=``):

    * ``"task"`` (default, for RL): invariant to where the robot stands in the world: the
      robot-frame error, ``ν``, ``ν_r``, ``ν̇_r``, three look-ahead points of the reference in the
      robot frame (0.25, 0.5, 1 s ahead) and the previous action.
    * ``"measurement"`` (for the classical controllers): the full measurement as a flat vector
      (:data:`MEASUREMENT_NAMES` then the task's extras). It carries the true slip velocities on
      the flexible plant: a controller that reads them must say so (they are privileged).

    ``env.unwrapped.observation_names`` names the fields in both modes.

    **info**: ``measurement`` (``time, pose, velocity, wheel_speeds, wheel_angles, torque``
    [applied, N m], ``reference`` {``pose, velocity, acceleration, omega_ddot``}, ``slip``),
    ``measurement_vector`` (the "measurement" observation, named by ``measurement_names``, in
    either mode: residual agents run a baseline on it), ``position_error`` and ``heading_error``
    (true state, for metrics), ``numerical_failure``,
    and ``collision`` (pymunk plant).

    **Episode**: truncated at ``duration`` (``dt`` × steps, at most 1e4 s); terminated when the
    robot loses the reference (``max_error``), on a collision that terminates, or on a
    *numerical failure*: the plant raised a math error (domain, division by zero, overflow), the
    new state is not valid (not finite, or beyond the physical bounds of
    :mod:`nh_envs.dynamics.bounds`: ``|x|, |y| ≤ 1e6 m``, speeds within 1e3 × the robot's top
    speed), or the observation would not be finite in float32. Then
    ``info["numerical_failure"]`` is True, the reward 0 and the observation the last valid one:
    an observation is never NaN or inf (:mod:`nh_envs.sim.step`; the vector env flags row by row
    with the same rule). ``reset`` refuses a start outside those bounds, naming the option.

    The nominal robot (``robot=``) is what controllers believe; ``friction``, ``mismatch``
    (factors on mass, inertia, wheel radius, half track, ...) and ``disturbance`` are properties
    of the true plant that the nominal model does not know.

    Version History
    ---------------
    * v0: initial release (rigid, flexible and pymunk plants; tracking, path following, parking).
    """

    metadata: dict[str, Any] = {"render_modes": ["human", "rgb_array"], "render_fps": 50}  # noqa: RUF012

    def __init__(
        self,
        task: str = "tracking",
        *,
        plant: str = "rigid",
        robot: str | RobotParams = "pioneer_p3dx",
        reference: str | Reference | Path | TargetPose | None = None,
        target: Sequence[float] | None = None,
        path_speed: float | Sequence[float] | None = None,
        dt: float = 0.02,
        duration: float = 20.0,
        n_substeps: int | None = None,
        friction: Any = None,
        mismatch: Mapping[str, float] | None = None,
        disturbance: Any = None,
        noise: Any = None,
        observation: str = "task",
        action_delay: bool = False,
        init_position: float = 0.1,
        init_heading: float = 0.1,
        initial_pose: Sequence[float] | None = None,
        initial_velocity: Sequence[float] = (0.0, 0.0),
        max_error: float | None = None,
        epsilon: float | None = None,
        grip: float | None = None,
        obstacles: Sequence[Mapping[str, Any]] | None = None,
        arena: float | Sequence[float] | None = None,
        collision_terminates: bool | None = None,
        randomize: Mapping[str, Any] | None = None,
        render_mode: str | None = None,
        **reference_kwargs: Any,
    ) -> None:
        if render_mode is not None:
            choice("render_mode", render_mode, self.metadata["render_modes"])
        self.render_mode = render_mode
        self.config, self.task = build_config(
            task,
            plant=plant,
            robot=robot,
            reference=reference,
            target=target,
            path_speed=path_speed,
            dt=dt,
            duration=duration,
            n_substeps=n_substeps,
            friction=friction,
            mismatch=mismatch,
            disturbance=disturbance,
            noise=noise,
            observation=observation,
            action_delay=action_delay,
            init_position=init_position,
            init_heading=init_heading,
            initial_pose=initial_pose,
            initial_velocity=initial_velocity,
            max_error=max_error,
            epsilon=epsilon,
            grip=grip,
            obstacles=obstacles,
            arena=arena,
            reference_kwargs=reference_kwargs,
        )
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
        self._dist = ep.disturbance
        #: the bounds of a valid state of this episode's robot (dynamics.bounds)
        self._bounds = state_bounds(ep.robot)
        states, events = self.plant.initial_state(
            np.array([ep.pose]), np.array([ep.velocity]), ep.robot
        )
        self._s = tuple(float(c) for c in states[0])
        collision = bool(events["collision"][0]) if self._has_collision else None
        self._t = 0.0
        self._k = 0
        self._mem = task.new_memory(ep.pose[0], ep.pose[1])
        self._prev_action = (0.0, 0.0)
        self._torque = (0.0, 0.0)
        self.trail = [(ep.pose[0], ep.pose[1])]
        cols, mvec, errors = observe(
            self.task, self.config, self.true_robot, self._snapshot(), self._prev_action, math
        )
        if not representable(cols, mvec):
            raise ValueError(
                "the start observation is not finite in float32 (check the reference's "
                f"parameters and the start state): {cols!r}"
            )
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
        cfg, robot = self.config, self.true_robot
        if cfg.action_delay:
            act = self._prev_action if self._k > 0 else (0.0, 0.0)
        else:
            act = a
        lim = self.nominal_robot.torque_limit  # the action is a fraction of the nominal limit
        torque = saturate_scalar((act[0] * lim, act[1] * lim), robot)  # applied: the true limit
        d = self._dist(self._t) if self._dist is not None else (0.0, 0.0)
        try:
            s_new, events = self.plant.step_scalar(self._s, torque, d, robot, cfg.dt)
        except MATH_ERRORS:  # a math domain error, a division by zero or an overflow
            self._k += 1
            return self._failure(a)
        self._k += 1
        if not self.plant.is_valid_scalar(s_new, robot, self._bounds):
            return self._failure(a)
        self._s = s_new
        collision = bool(events["collision"]) if self._has_collision else None
        self._t = self._k * cfg.dt
        self._torque = torque
        pa = self._prev_action
        self._prev_action = a
        try:
            cols, reward, terminated, truncated, mvec, errors = transition(
                self.task,
                cfg,
                robot,
                self._snapshot(),
                self._k,
                a,
                pa,
                a,
                collision,
                self.collision_terminates,
                math,
            )
        except MATH_ERRORS:
            return self._failure(a)
        if not representable(cols, mvec):  # the float32 observation would overflow
            return self._failure(a)
        obs, info = self._finish(cols, mvec, errors, collision)
        self._last_obs = obs
        if self.render_mode is not None:
            self.trail.append((self._s[0], self._s[1]))
            if self.render_mode == "human":
                self.render()
        return obs, reward, terminated, truncated, info

    def _failure(
        self, a: tuple[float, float]
    ) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """A numerical failure (:mod:`nh_envs.dynamics.bounds`): the episode ends, the last
        valid observation is returned with reward 0 and ``info["numerical_failure"]``."""
        self._prev_action = a
        info = {"numerical_failure": True, "position_error": math.nan, "heading_error": math.nan}
        return self._last_obs.copy(), 0.0, True, False, info

    def _snapshot(self) -> Snapshot:
        """The current true state as the step core's components (with the noise draws)."""
        s, cfg = self._s, self.config
        return Snapshot(
            self._t,
            (s[0], s[1], s[2]),
            self.plant.observe_scalar(s, self.true_robot),
            (s[3], s[4]),
            self._torque,
            self._mem,
            self.np_random.normal(size=5).tolist() if cfg.noisy else None,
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
        return self._s

    @property
    def last_info(self) -> dict[str, Any] | None:
        """The ``info`` of the last reset or step that observed a state (renderers read it)."""
        return self._info

    @property
    def time(self) -> float:
        return self._t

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
