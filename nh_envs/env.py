"""``NonholonomicEnv``: one Gymnasium env for every task and plant of nh-envs."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from .dynamics import make_plant
from .dynamics.disturbance import Disturbance, DisturbanceSpec, make_disturbance_spec
from .dynamics.plant import Plant
from .dynamics.rigid import body_velocity
from .params import RobotParams, get_robot
from .references import (
    Path,
    Reference,
    TargetPose,
    check_feasible,
    make_path,
    make_reference,
)
from .tasks import (
    TASKS,
    ParkingTask,
    PathFollowingTask,
    Task,
    TaskOut,
    TrackingTask,
    tracking_reward,
    wrap_angle,
)

__all__ = [
    "NonholonomicEnv",
    "EnvConfig",
    "Episode",
    "MEASUREMENT_NAMES",
    "new_episode",
    "observe_components",
    "build_measurement_info",
]

#: the fields of the "measurement" observation shared by every task (then the task's extras)
MEASUREMENT_NAMES: tuple[str, ...] = (
    "time",
    "x",
    "y",
    "theta",
    "v",
    "omega",
    "wheel_speed_R",
    "wheel_speed_L",
    "wheel_angle_R",
    "wheel_angle_L",
    "torque_R",
    "torque_L",
    "ref_x",
    "ref_y",
    "ref_theta",
    "ref_v",
    "ref_omega",
    "ref_dv",
    "ref_domega",
    "ref_ddomega",
    "slip_w",
    "slip_R",
    "slip_L",
)
_ACTION_NAMES = ("prev_action_R", "prev_action_L")
_OBS_MODES = ("task", "measurement")


def _pair(name: str, value: Any, positive: bool = False) -> tuple[float, float]:
    arr = np.asarray(value, dtype=float).reshape(-1)
    if arr.size != 2 or not np.all(np.isfinite(arr)) or (positive and np.any(arr < 0)):
        rule = "two finite numbers >= 0" if positive else "two finite numbers"
        raise ValueError(f"{name} must be {rule}, got {value!r}")
    return float(arr[0]), float(arr[1])


def _triple(name: str, value: Any) -> tuple[float, float, float]:
    arr = np.asarray(value, dtype=float).reshape(-1)
    if arr.size != 3 or not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be three finite numbers (x, y, θ), got {value!r}")
    return float(arr[0]), float(arr[1]), float(arr[2])


_MISMATCH_FIELDS = ("mass", "inertia", "wheel_radius", "half_track", "wheel_inertia", "com_offset")


@dataclass(frozen=True, slots=True)
class EnvConfig:
    """The validated, flat configuration of a :class:`NonholonomicEnv` (JSON-able kwargs)."""

    task: str = "tracking"
    plant: str = "rigid"
    robot: RobotParams = field(default_factory=lambda: get_robot("pioneer_p3dx"))
    dt: float = 0.02  # control period [s]
    duration: float = 20.0  # episode length [s] (truncation)
    n_substeps: int | None = None  # plant substeps per control period (None: plant default)
    friction: tuple[float, float] | None = None  # true (c_v [N m s], c_c [N m]) per wheel
    mismatch: tuple[tuple[str, float], ...] = ()  # true = nominal field x factor
    disturbance: DisturbanceSpec = field(default_factory=DisturbanceSpec)
    noise_pose: tuple[float, float, float] = (0.0, 0.0, 0.0)  # σ of x, y [m], θ [rad]
    noise_wheel: float = 0.0  # σ of the wheel speeds [rad/s]
    observation: str = "task"
    action_delay: bool = False  # apply the previous action (one-step actuation delay)
    init_position: float = 0.1  # half-width of the uniform start offset in x, y [m]
    init_heading: float = 0.1  # half-width of the uniform start offset in θ [rad]
    initial_pose: tuple[float, float, float] | None = None  # a fixed start (paper experiments)
    initial_velocity: tuple[float, float] = (0.0, 0.0)  # (v, ω) at the start
    max_error: float | None = None  # lost-the-reference distance [m] (None: task default)
    plant_options: tuple[tuple[str, Any], ...] = ()  # e.g. epsilon, grip, obstacles

    def __post_init__(self) -> None:
        if self.task not in TASKS:
            raise ValueError(f"unknown task {self.task!r}; choose one of {sorted(TASKS)}")
        if self.observation not in _OBS_MODES:
            raise ValueError(f"observation must be one of {_OBS_MODES}, got {self.observation!r}")
        for name in ("dt", "duration"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a finite number > 0 [s], got {v!r}")
        if self.duration < self.dt:
            raise ValueError(f"duration ({self.duration}) must be >= dt ({self.dt})")
        for name in ("init_position", "init_heading", "noise_wheel"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"{name} must be finite and >= 0, got {v!r}")
        if min(self.noise_pose) < 0:
            raise ValueError(f"noise pose σ must be >= 0, got {self.noise_pose}")
        for k, f in self.mismatch:
            if k not in _MISMATCH_FIELDS:
                raise ValueError(
                    f"mismatch key {k!r} is not a robot field; valid: {list(_MISMATCH_FIELDS)}"
                )
            if not (math.isfinite(f) and f > 0):
                raise ValueError(f"mismatch factor for {k!r} must be > 0, got {f!r}")

    @property
    def max_steps(self) -> int:
        return int(round(self.duration / self.dt))

    def true_robot(self, nominal: RobotParams | None = None) -> RobotParams:
        """The plant's robot: the nominal one with the mismatch factors and the friction."""
        r = self.robot if nominal is None else nominal
        if self.mismatch:
            r = r.scaled(**dict(self.mismatch))
        if self.friction is not None:
            r = r.replace(viscous_friction=self.friction[0], coulomb_friction=self.friction[1])
        return r


def _parse_friction(value: Any) -> tuple[float, float] | None:
    if value is None:
        return None
    if isinstance(value, Mapping):
        unknown = sorted(set(value) - {"viscous", "coulomb"})
        if unknown:
            raise TypeError(f"friction got unknown key(s) {unknown}; valid: viscous, coulomb")
        return _pair(
            "friction", (value.get("viscous", 0.0), value.get("coulomb", 0.0)), positive=True
        )
    return _pair("friction", value, positive=True)


def _parse_noise(value: Any) -> tuple[tuple[float, float, float], float]:
    if value is None:
        return (0.0, 0.0, 0.0), 0.0
    if isinstance(value, (int, float)):
        return (float(value), float(value), float(value)), float(value)
    if isinstance(value, Mapping):
        unknown = sorted(set(value) - {"pose", "wheel_speeds"})
        if unknown:
            raise TypeError(f"noise got unknown key(s) {unknown}; valid: pose, wheel_speeds")
        pose = np.asarray(value.get("pose", 0.0), dtype=float).reshape(-1)
        if pose.size == 1:
            pose = np.repeat(pose, 3)
        if pose.size != 3 or not np.all(np.isfinite(pose)) or np.any(pose < 0):
            raise ValueError(f"noise['pose'] must be one σ or three σ >= 0, got {value!r}")
        wheel = float(value.get("wheel_speeds", 0.0))
        return (float(pose[0]), float(pose[1]), float(pose[2])), wheel
    raise TypeError(f"noise must be None, a number or a dict, got {value!r}")


@dataclass
class Episode:
    """What one reset draws: the task, the robots, the disturbance and the start state."""

    task: Task
    nominal: RobotParams
    robot: RobotParams  # the plant's true robot
    disturbance: Disturbance | None
    pose: tuple[float, float, float]
    velocity: tuple[float, float]


def new_episode(
    cfg: EnvConfig,
    task: Task,
    rng: np.random.Generator,
    options: Mapping[str, Any] | None,
    nominal: RobotParams | None = None,
    draw: Any = None,
) -> Episode:
    """Draw one episode from the env's seeded generator (the single and the vector env share it).

    ``options`` may hold ``pose`` (x, y, θ) and ``velocity`` (v, ω): they set the start exactly.
    Without them the start is ``cfg.initial_pose`` if given, else the reference's start plus a
    seeded uniform offset (``init_position``, ``init_heading``); parking starts uniformly in a
    2 m box around the target with any heading.

    ``draw`` (a :class:`~nh_envs.randomization.EpisodeDraw`, from ``randomize=``) scales the true
    robot, sets its friction, replaces the disturbance and the start-offset widths; the nominal
    robot stays ``nominal``.
    """
    options = dict(options or {})
    unknown = sorted(set(options) - {"pose", "velocity"})
    if unknown:
        raise ValueError(f"reset options got unknown key(s) {unknown}; valid: pose, velocity")
    nominal = cfg.robot if nominal is None else nominal
    robot = cfg.true_robot(nominal)
    init_position, init_heading, dist_spec = cfg.init_position, cfg.init_heading, cfg.disturbance
    if draw is not None:
        if draw.factors:
            robot = robot.scaled(**dict(draw.factors))
        fr = {
            k: v
            for k, v in zip(("viscous_friction", "coulomb_friction"), draw.friction)
            if v is not None
        }
        if fr:
            robot = robot.replace(**fr)
        if draw.init_position is not None:
            init_position = draw.init_position
        if draw.init_heading is not None:
            init_heading = draw.init_heading
        if draw.disturbance is not None:
            dist_spec = draw.disturbance
    # draw everything in a fixed order, whether or not options override it (determinism)
    if isinstance(task, ParkingTask):
        tx, ty, _ = task.start_pose()
        while True:
            ox, oy = rng.uniform(-2.0, 2.0, size=2)
            if ox * ox + oy * oy >= 0.25:
                break
        drawn = (tx + float(ox), ty + float(oy), float(rng.uniform(-math.pi, math.pi)))
    else:
        x0, y0, th0 = task.start_pose()
        off = rng.uniform(-1.0, 1.0, size=3)
        drawn = (
            x0 + init_position * float(off[0]),
            y0 + init_position * float(off[1]),
            th0 + init_heading * float(off[2]),
        )
    dist = dist_spec.draw(rng) if dist_spec.kind != "none" else None
    if "pose" in options:
        pose = _triple("options['pose']", options["pose"])
    elif cfg.initial_pose is not None:
        pose = cfg.initial_pose
    else:
        pose = drawn
    velocity = (
        _pair("options['velocity']", options["velocity"])
        if "velocity" in options
        else cfg.initial_velocity
    )
    return Episode(task, nominal, robot, dist, pose, velocity)


def observe_components(
    task: Task,
    t: Any,
    pose: tuple[Any, Any, Any],
    meas: Sequence[Any],
    wheel_angles: tuple[Any, Any],
    torque: tuple[Any, Any],
    mem: Any,
    m: Any,
) -> tuple[TaskOut, list[Any]]:
    """The task evaluation and the measurement vector (components: floats or arrays).

    ``meas`` is the plant's ``(v, ω, ΩR, ΩL, slip_w, slip_R, slip_L)``, already noisy if the
    env adds noise; ``pose`` likewise.
    """
    x, y, th = pose
    v, w = meas[0], meas[1]
    out = task.evaluate(t, x, y, th, v, w, mem, m)
    ref = out.ref
    measurement = [
        t,
        x,
        y,
        wrap_angle(th, m),
        v,
        w,
        meas[2],
        meas[3],
        wheel_angles[0],
        wheel_angles[1],
        torque[0],
        torque[1],
        ref.x,
        ref.y,
        wrap_angle(ref.theta, m),
        ref.v,
        ref.omega,
        ref.dv,
        ref.domega,
        ref.ddomega,
        meas[4],
        meas[5],
        meas[6],
        *out.extras,
    ]
    return out, measurement


def build_measurement_info(values: Sequence[float], extras: tuple[str, ...]) -> dict[str, Any]:
    """``info["measurement"]`` from one measurement vector (plain floats and tuples)."""
    v = values
    info: dict[str, Any] = {
        "time": v[0],
        "pose": (v[1], v[2], v[3]),
        "velocity": (v[4], v[5]),
        "wheel_speeds": (v[6], v[7]),
        "wheel_angles": (v[8], v[9]),
        "torque": (v[10], v[11]),
        "reference": {
            "pose": (v[12], v[13], v[14]),
            "velocity": (v[15], v[16]),
            "acceleration": (v[17], v[18]),
            "omega_ddot": v[19],
        },
        "slip": (v[20], v[21], v[22]),
    }
    for i, name in enumerate(extras):
        info[name] = v[23 + i]
    return info


_ENV_KWARGS = (
    "plant",
    "robot",
    "reference",
    "target",
    "path_speed",
    "dt",
    "duration",
    "n_substeps",
    "friction",
    "mismatch",
    "disturbance",
    "noise",
    "observation",
    "action_delay",
    "init_position",
    "init_heading",
    "initial_pose",
    "initial_velocity",
    "max_error",
    "epsilon",
    "grip",
    "obstacles",
    "arena",
    "collision_terminates",
    "randomize",
    "render_mode",
)


def _build_task(
    task: str,
    reference: str | Reference | Path | TargetPose | None,
    reference_kwargs: dict[str, Any],
    target: Any,
    path_speed: Any,
    duration: float,
    max_error: float | None,
) -> Task:
    kw = {} if max_error is None else {"max_error": max_error}
    if task == "parking":
        if reference_kwargs:
            raise TypeError(
                f"Parking got unknown kwarg(s) {sorted(reference_kwargs)}; "
                f"env kwargs are {list(_ENV_KWARGS)}"
            )
        if isinstance(reference, TargetPose):
            tgt = reference
        else:
            tgt = TargetPose(*_triple("target", (0.0, 0.0, 0.0) if target is None else target))
        return ParkingTask(tgt, **kw)
    if target is not None:
        raise TypeError("target= is a Parking kwarg; tracking and path following take reference=")
    name = "lemniscate" if reference is None else reference
    if task == "path_following":
        path = _with_kwarg_context(make_path, name, reference_kwargs)
        return PathFollowingTask(path, 0.5 if path_speed is None else path_speed, duration, **kw)
    if path_speed is not None:
        raise TypeError("path_speed= is a PathFollowing kwarg")
    ref = _with_kwarg_context(make_reference, name, reference_kwargs)
    return TrackingTask(ref, **kw)


def _with_kwarg_context(factory: Any, name: Any, kwargs: dict[str, Any]) -> Any:
    try:
        return factory(name, **kwargs)
    except TypeError as exc:
        raise TypeError(
            f"{exc} (kwargs that are not env kwargs {list(_ENV_KWARGS)} go to the reference)"
        ) from None


class NonholonomicEnv(gym.Env[np.ndarray, np.ndarray]):
    """A torque-driven differential-drive robot on a rigid, flexible (ε-slip) or pymunk plant.

    **Tasks** (chosen by the registered id): ``tracking`` of a time-indexed reference,
    ``path_following`` of a geometric path at a speed profile, and ``parking`` at a target pose
    (:mod:`nh_envs.tasks` documents the errors and the reward).

    **Action**: ``Box(-1, 1, (2,))``, the fraction of each wheel's torque limit ``(τR, τL)/τ_max``.
    Out-of-range actions are clipped; a non-finite action raises ``ValueError``.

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

    **Episode**: truncated at ``duration`` (``dt`` × steps); terminated when the robot loses the
    reference (``max_error``), on a numerical failure (``info["numerical_failure"]``; the last
    finite observation is returned, never NaN) or a collision that terminates.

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
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode must be one of {self.metadata['render_modes']} or None, "
                f"got {render_mode!r}"
            )
        self.render_mode = render_mode
        plant_options: dict[str, Any] = {}
        for key, val in (
            ("epsilon", epsilon),
            ("grip", grip),
            ("obstacles", obstacles),
            ("arena", arena),
        ):
            if val is not None:
                plant_options[key] = val
        if mismatch is not None and not isinstance(mismatch, Mapping):
            raise TypeError(f"mismatch must be a dict of factors, got {mismatch!r}")
        noise_pose, noise_wheel = _parse_noise(noise)
        self.config = EnvConfig(
            task=task,
            plant=plant,
            robot=get_robot(robot),
            dt=float(dt),
            duration=float(duration),
            n_substeps=n_substeps,
            friction=_parse_friction(friction),
            mismatch=tuple(sorted((str(k), float(v)) for k, v in (mismatch or {}).items())),
            disturbance=make_disturbance_spec(disturbance),
            noise_pose=noise_pose,
            noise_wheel=noise_wheel,
            observation=observation,
            action_delay=bool(action_delay),
            init_position=float(init_position),
            init_heading=float(init_heading),
            initial_pose=None if initial_pose is None else _triple("initial_pose", initial_pose),
            initial_velocity=_pair("initial_velocity", initial_velocity),
            max_error=max_error,
            plant_options=tuple(sorted(plant_options.items())),
        )
        self.task: Task = _build_task(
            task,
            reference,
            dict(reference_kwargs),
            target,
            path_speed,
            self.config.duration,
            max_error,
        )
        self._plant_key: tuple[str, tuple[tuple[str, Any], ...]] = (
            self.config.plant,
            self.config.plant_options,
        )
        self.plant: Plant = self._make_plant()
        self.collision_terminates = (
            task == "parking" if collision_terminates is None else bool(collision_terminates)
        )
        self.randomizer: Any = None  # a nh_envs.randomization.Randomizer when randomize= is set
        self.randomize: dict[str, Any] | None = None
        if randomize is not None:
            from .randomization import Randomizer

            self.randomizer = Randomizer.from_kwarg(randomize, self.config)
            #: the JSON form of ``randomize=`` (cards record it)
            self.randomize = self.randomizer.to_dict()
        self.nominal_robot: RobotParams = self.config.robot
        self.true_robot: RobotParams = self.config.true_robot()
        if isinstance(self.task, TrackingTask):  # an infeasible request warns (models.md)
            check_feasible(self.task.reference, self.true_robot, duration=self.config.duration)

        names = self._observation_names(self.task)
        self.observation_names: tuple[str, ...] = names
        #: the fields of ``info["measurement_vector"]`` (the "measurement" observation)
        self.measurement_names: tuple[str, ...] = (
            *MEASUREMENT_NAMES,
            *self.task.measurement_extras,
        )
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(len(names),), dtype=np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        self._episode: Episode | None = None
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
        return (*MEASUREMENT_NAMES, *task.measurement_extras)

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
            draw = self.randomizer.sample(rng, self)
            task = self.task = draw.task
            cfg = self.config
            if draw.plant is None or draw.plant == cfg.plant:  # the env's options, then the draw's
                key = (
                    cfg.plant,
                    tuple(sorted({**dict(cfg.plant_options), **dict(draw.plant_options)}.items())),
                )
            else:
                key = (draw.plant, tuple(sorted(draw.plant_options)))
            if key != self._plant_key:  # rebuild only on a change (plants are cheap to build)
                self._plant_key = key
                self.plant = self._make_plant()
        ep = new_episode(self.config, task, rng, options, None, draw)
        self._episode = ep
        self.nominal_robot, self.true_robot = ep.nominal, ep.robot
        self._dist = ep.disturbance
        states, events = self.plant.initial_state(
            np.array([ep.pose]), np.array([ep.velocity]), ep.robot
        )
        self._s = tuple(float(c) for c in states[0])
        has_collision = "collision" in self.plant.event_names
        self._collision = bool(events["collision"][0]) if has_collision else None
        self._t = 0.0
        self._k = 0
        self._mem = task.new_memory(ep.pose[0], ep.pose[1])
        self._prev_action = (0.0, 0.0)
        self._torque = (0.0, 0.0)
        self.trail = [(ep.pose[0], ep.pose[1])]
        obs, info = self._observe()
        self._last_obs = obs
        if self.render_mode == "human":
            self.render()
        return obs, info

    def _check_action(self, action: Any) -> tuple[float, float]:
        if type(action) is np.ndarray and action.shape == (2,):  # the common case, fast
            a0, a1 = float(action[0]), float(action[1])
            if math.isfinite(a0) and math.isfinite(a1):
                return min(max(a0, -1.0), 1.0), min(max(a1, -1.0), 1.0)
        a = np.asarray(action, dtype=float)
        if a.size != 2:
            raise ValueError(f"action must have 2 entries (τR, τL fractions), got shape {a.shape}")
        a = a.reshape(2)
        if not np.all(np.isfinite(a)):
            raise ValueError(f"action must be finite, got {action!r}")
        return min(max(float(a[0]), -1.0), 1.0), min(max(float(a[1]), -1.0), 1.0)

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self._episode is None:
            raise RuntimeError("call reset() before step()")
        a_r, a_l = self._check_action(action)
        robot = self.true_robot
        act = self._prev_action if self.config.action_delay and self._k > 0 else (a_r, a_l)
        if self.config.action_delay and self._k == 0:
            act = (0.0, 0.0)
        lim = robot.torque_limit
        torque = (act[0] * lim, act[1] * lim)
        d = self._dist(self._t) if self._dist is not None else (0.0, 0.0)
        s_new, events = self.plant.step_scalar(self._s, torque, d, robot, self.config.dt)
        self._k += 1
        if not all(map(math.isfinite, s_new)):
            info = {
                "numerical_failure": True,
                "position_error": math.nan,
                "heading_error": math.nan,
            }
            self._prev_action = (a_r, a_l)
            return self._last_obs.copy(), 0.0, True, False, info
        self._s = s_new
        if "collision" in self.plant.event_names:
            self._collision = bool(events["collision"])
        self._t = self._k * self.config.dt
        self._torque = torque
        pa = self._prev_action
        self._prev_action = (a_r, a_l)
        obs, info = self._observe()
        w = self.task.weights
        rho, e_h, dv = self._true_errors
        reward = float(tracking_reward(rho, e_h, a_r, a_l, pa[0], pa[1], w, math, dv))
        terminated = bool(self._true_errors[0] > self.task.max_error)
        if info.get("collision") and self.collision_terminates:
            terminated = True
        truncated = (self._k >= self.config.max_steps) or self.task.finished(self._t, self._mem)
        self._last_obs = obs
        if self.render_mode is not None:
            self.trail.append((self._s[0], self._s[1]))
            if self.render_mode == "human":
                self.render()
        return obs, reward, terminated, bool(truncated), info

    def _observe(self) -> tuple[np.ndarray, dict[str, Any]]:
        s, robot, cfg = self._s, self.true_robot, self.config
        meas = self.plant.observe_scalar(s, robot)
        pose = (s[0], s[1], s[2])
        noisy = cfg.noise_wheel > 0 or any(cfg.noise_pose)
        if noisy:
            z = self.np_random.normal(size=5)  # (x, y, θ, ΩR, ΩL), the vector env's order
            sp = cfg.noise_pose
            pose_m = (
                s[0] + float(z[0]) * sp[0],
                s[1] + float(z[1]) * sp[1],
                s[2] + float(z[2]) * sp[2],
            )
            om_r = meas[2] + float(z[3]) * cfg.noise_wheel
            om_l = meas[3] + float(z[4]) * cfg.noise_wheel
            v_m, w_m = body_velocity(om_r, om_l, robot)
            meas_m = (v_m, w_m, om_r, om_l, *meas[4:])
        else:
            pose_m, meas_m = pose, meas
        out, mvec = observe_components(
            self.task, self._t, pose_m, meas_m, (s[3], s[4]), self._torque, self._mem, math
        )
        if noisy:  # metrics and reward read the true state
            true_out = self.task.evaluate(self._t, *pose, meas[0], meas[1], list(self._mem), math)
            self._true_errors = (
                float(true_out.reward_rho),
                float(true_out.head_err),
                float(true_out.dv),
            )
        else:
            self._true_errors = (float(out.reward_rho), float(out.head_err), float(out.dv))
        self._last_out = out
        mobs = np.array(mvec, dtype=np.float32)
        if cfg.observation == "task":
            obs = np.array([*out.obs, *self._prev_action], dtype=np.float32)
        else:
            obs = mobs
        info: dict[str, Any] = {
            "measurement": build_measurement_info(mvec, self.task.measurement_extras),
            "measurement_vector": mobs,
            "position_error": self._true_errors[0],
            "heading_error": self._true_errors[1],
            "numerical_failure": False,
        }
        if self._collision is not None:
            info["collision"] = self._collision
        return obs, info

    # -- conveniences -----------------------------------------------------------------
    @property
    def state(self) -> tuple[float, ...]:
        """The plant's true state tuple (read-only view for renderers and tests)."""
        return self._s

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
