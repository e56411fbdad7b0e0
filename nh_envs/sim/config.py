"""The env's configuration: its flat, JSON-able kwargs parsed once into an :class:`EnvConfig`.

:func:`build_config` turns the keyword arguments of :class:`~nh_envs.env.NonholonomicEnv`
(``gym.make(id, **kwargs)``) into a frozen :class:`EnvConfig` and the episode's
:class:`~nh_envs.sim.tasks.Task`. Every kwarg is validated here, by :mod:`nh_envs.validation`,
with a message that names it; kwargs that are not env kwargs go to the reference's factory.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from ..dynamics.bounds import check_start
from ..dynamics.disturbance import DisturbanceSpec, make_disturbance_spec
from ..errors import unexpected_kwargs
from ..params import RobotParams, get_robot
from ..references import Path, Reference, TargetPose, make_path, make_reference
from ..validation import (
    InvalidTypeError,
    boolean,
    choice,
    is_real,
    nonneg,
    pair,
    positive,
    real,
    triple,
)
from .kwargs import ENV_KWARGS
from .tasks import TASKS, ParkingTask, PathFollowingTask, Task, TrackingTask

__all__ = [
    "EnvConfig",
    "ENV_KWARGS",
    "OBS_MODES",
    "MAX_DT",
    "MAX_DURATION",
    "MAX_NOISE",
    "MAX_START_OFFSET",
    "build_config",
    "build_task",
]

OBS_MODES = ("task", "measurement")
#: the longest control period ``dt`` [s]
MAX_DT = 1.0
#: the longest episode ``duration`` [s] (2.8 h; at dt = 0.01 that is 1e6 steps)
MAX_DURATION = 1e4
#: the largest noise σ (pose [m] and [rad], wheel speeds [rad/s])
MAX_NOISE = 1e3
#: the largest start-offset half-width ``init_position`` [m] and ``init_heading`` [rad]
MAX_START_OFFSET = 1e5
MISMATCH_FIELDS = (
    "mass",
    "inertia",
    "wheel_radius",
    "half_track",
    "wheel_inertia",
    "com_offset",
    "torque_limit",  # the true actuators' limit (the action stays a fraction of the nominal)
)


@dataclass(frozen=True, slots=True)
class EnvConfig:
    """The validated, flat configuration of a :class:`NonholonomicEnv` (JSON-able kwargs)."""

    task: str = "tracking"
    plant: str = "rigid"
    robot: RobotParams = field(default_factory=lambda: get_robot("pioneer_p3dx"))
    dt: float = 0.02  # control period, in (0, MAX_DT = 1] [s]
    duration: float = 20.0  # episode length (truncation), in [dt, MAX_DURATION = 1e4] [s]
    n_substeps: int | None = None  # plant substeps per control period (None: plant default)
    friction: tuple[float, float] | None = None  # true (c_v [N m s], c_c [N m]) per wheel
    mismatch: tuple[tuple[str, float], ...] = ()  # true = nominal field x factor
    disturbance: DisturbanceSpec = field(default_factory=DisturbanceSpec)
    noise_pose: tuple[float, float, float] = (0.0, 0.0, 0.0)  # σ of x, y [m], θ [rad], <= 1e3
    noise_wheel: float = 0.0  # σ of the wheel speeds, <= MAX_NOISE = 1e3 [rad/s]
    observation: str = "task"
    action_delay: bool = False  # apply the previous action (one-step actuation delay)
    init_position: float = 0.1  # half-width of the uniform start offset in x, y, <= 1e5 [m]
    init_heading: float = 0.1  # half-width of the uniform start offset in θ, <= 1e5 [rad]
    # a fixed start (paper experiments): |x|, |y| <= 1e6 m, |θ| <= 1e6 rad (dynamics.bounds)
    initial_pose: tuple[float, float, float] | None = None
    # (v, ω) at the start, within the true robot's state bounds (dynamics.bounds)
    initial_velocity: tuple[float, float] = (0.0, 0.0)
    max_error: float | None = None  # lost-the-reference distance [m] (None: task default)
    plant_options: tuple[tuple[str, Any], ...] = ()  # e.g. epsilon, grip, obstacles

    def __post_init__(self) -> None:
        choice("task", self.task, sorted(TASKS))
        choice("observation", self.observation, OBS_MODES)
        positive("dt", self.dt, unit="s", hi=MAX_DT)
        positive("duration", self.duration, unit="s", hi=MAX_DURATION)
        if self.duration < self.dt:
            raise ValueError(f"duration ({self.duration}) must be >= dt ({self.dt})")
        for name in ("init_position", "init_heading"):
            nonneg(name, getattr(self, name), hi=MAX_START_OFFSET)
        nonneg("noise_wheel", self.noise_wheel, hi=MAX_NOISE)
        triple("noise pose σ", self.noise_pose, lo=0.0, hi=MAX_NOISE)
        boolean("action_delay", self.action_delay)
        for k, f in self.mismatch:
            if k not in MISMATCH_FIELDS:
                raise ValueError(
                    f"mismatch key {k!r} is not a robot field; valid: {list(MISMATCH_FIELDS)}"
                )
            positive(f"mismatch factor for {k!r}", f)

    @property
    def max_steps(self) -> int:
        return int(round(self.duration / self.dt))

    @property
    def noisy(self) -> bool:
        """Whether the env adds measurement noise."""
        return self.noise_wheel > 0 or any(self.noise_pose)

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
        value = (value.get("viscous", 0.0), value.get("coulomb", 0.0))
    return pair("friction", value, lo=0.0, hi=1e6, what="(c_v [N m s], c_c [N m]) <= 1e6")


def _parse_noise(value: Any) -> tuple[tuple[float, float, float], float]:
    if value is None:
        return (0.0, 0.0, 0.0), 0.0
    if isinstance(value, Mapping):
        unknown = sorted(set(value) - {"pose", "wheel_speeds"})
        if unknown:
            raise TypeError(f"noise got unknown key(s) {unknown}; valid: pose, wheel_speeds")
        pose = triple("noise['pose']", value.get("pose", 0.0), broadcast=True, lo=0.0, hi=MAX_NOISE)
        wheel = nonneg("noise['wheel_speeds']", value.get("wheel_speeds", 0.0), hi=MAX_NOISE)
        return pose, wheel
    if not is_real(value):
        raise InvalidTypeError(f"noise must be None, a number or a dict, got {value!r}")
    sigma = nonneg("noise", value, hi=MAX_NOISE)
    return (sigma, sigma, sigma), sigma


def _parse_mismatch(value: Any) -> tuple[tuple[str, float], ...]:
    if value is None:
        return ()
    if not isinstance(value, Mapping):
        raise InvalidTypeError(f"mismatch must be a dict of factors, got {value!r}")
    return tuple(
        sorted(
            (str(k), real(f"mismatch[{k!r}]", v, lo=0.0, lo_open=True)) for k, v in value.items()
        )
    )


def build_task(
    task: str,
    reference: str | Reference | Path | TargetPose | None,
    reference_kwargs: dict[str, Any],
    target: Any,
    path_speed: Any,
    duration: float,
    max_error: float | None,
) -> Task:
    """The task object of one env (its reference, path or target built from the kwargs)."""
    kw = {} if max_error is None else {"max_error": max_error}
    if task == "parking":
        if reference_kwargs:
            raise unexpected_kwargs(
                "Parking", reference_kwargs, f"env kwargs are {list(ENV_KWARGS)}", what="kwarg"
            )
        if isinstance(reference, TargetPose):
            tgt = reference
        else:
            xyz = triple("target", (0.0, 0.0, 0.0) if target is None else target, what="(x, y, θ)")
            tgt = TargetPose(*xyz)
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
        if isinstance(exc, InvalidTypeError):
            raise
        raise TypeError(
            f"{exc} (kwargs that are not env kwargs {list(ENV_KWARGS)} go to the reference)"
        ) from None


def build_config(
    task: str, kwargs: Mapping[str, Any], reference_kwargs: Mapping[str, Any]
) -> tuple[EnvConfig, Task]:
    """Validate the env's kwargs: the frozen config and the task (see the module docstring).

    ``kwargs`` holds every env kwarg of :data:`~nh_envs.sim.kwargs.ENV_KWARG_SPECS` (with its
    default where not given: :func:`~nh_envs.sim.kwargs.split_kwargs`); ``reference_kwargs``
    the others, for the reference's factory.
    """
    plant, robot, max_error = kwargs["plant"], kwargs["robot"], kwargs["max_error"]
    epsilon, grip, obstacles, arena = (
        kwargs["epsilon"],
        kwargs["grip"],
        kwargs["obstacles"],
        kwargs["arena"],
    )
    initial_pose = kwargs["initial_pose"]
    choice("task", task, sorted(TASKS))
    if not isinstance(plant, str):
        raise InvalidTypeError(f"plant must be a plant name (a string), got {plant!r}")
    plant_options = {
        key: val
        for key, val in (
            # typed here (the message names the kwarg); their ranges are the plant's
            ("epsilon", None if epsilon is None else real("epsilon", epsilon)),
            ("grip", None if grip is None else real("grip", grip)),
            ("obstacles", obstacles),
            ("arena", arena),
        )
        if val is not None
    }
    noise_pose, noise_wheel = _parse_noise(kwargs["noise"])
    if max_error is not None:
        positive("max_error", max_error, unit="m")
    config = EnvConfig(
        task=task,
        plant=plant,
        robot=get_robot(robot),
        dt=real("dt", kwargs["dt"]),
        duration=real("duration", kwargs["duration"]),
        n_substeps=kwargs["n_substeps"],
        friction=_parse_friction(kwargs["friction"]),
        mismatch=_parse_mismatch(kwargs["mismatch"]),
        disturbance=make_disturbance_spec(kwargs["disturbance"]),
        noise_pose=noise_pose,
        noise_wheel=noise_wheel,
        observation=kwargs["observation"],
        action_delay=boolean("action_delay", kwargs["action_delay"]),
        init_position=real("init_position", kwargs["init_position"]),
        init_heading=real("init_heading", kwargs["init_heading"]),
        initial_pose=None if initial_pose is None else triple("initial_pose", initial_pose),
        initial_velocity=pair("initial_velocity", kwargs["initial_velocity"], what="(v, ω)"),
        max_error=None if max_error is None else float(max_error),
        plant_options=tuple(sorted(plant_options.items())),
    )
    if config.initial_pose is not None:
        check_start(config.initial_pose, (0.0, 0.0), config.robot, pose_name="initial_pose")
    try:
        true_robot = config.true_robot()
    except ValueError as exc:
        raise ValueError(f"{exc} (the true robot: robot x mismatch, with friction)") from None
    check_start(
        (0.0, 0.0, 0.0), config.initial_velocity, true_robot, velocity_name="initial_velocity"
    )
    built = build_task(
        task,
        kwargs["reference"],
        dict(reference_kwargs),
        kwargs["target"],
        kwargs["path_speed"],
        config.duration,
        max_error,
    )
    return config, built
