"""Tasks: tracking, path following and parking.

A task owns its error coordinates, its reward, its termination and the task part of the
observation. Everything is written on *components* (floats with ``m = math`` for the single
env's fast path, ``(N,)`` arrays with ``m = numpy`` for the vector env), so the two envs run
the same formulas.

Error coordinates
    Tracking (Kanayama; Fierro & Lewis (1997), eq. (19); Lang (2013))::

        e1 =  cos θ (xr − x) + sin θ (yr − y)
        e2 = −sin θ (xr − x) + cos θ (yr − y)
        e3 =  θr − θ  (wrapped to (−π, π])

    Path following (Serret–Frenet, LAJD (2021), §2.1): arclength ``s`` of the closest path point, signed
    lateral distance ``d`` (positive to the left of the path direction) and relative heading
    ``α = θ − θ_path(s)``.

    Parking: the tracking errors with the constant target pose as the reference.

Reward (all tasks; bounded in ``[−0.45, 1]`` for actions in [−1, 1])::

    r = w_g exp(−(ρ/σ)²) + w_s exp(−ρ/λ) + w_h exp(−(e_h/σ_h)²) [+ w_v exp(−((v − v*)/σ_v)²)]
        − 0.05 |a|²/2 − 0.1 |a − a_prev|²/2

``ρ`` is the task's distance (tracking: ‖p − p_r‖, path: |d|, parking: ‖p − p_target‖), ``e_h`` its
heading error, ``a`` the normalised action (docs/models.md, "Reward (chosen)", gives the weights per
task and why each term is there). The Gaussian (σ = 0.1 m) pays for coarse tracking; the sharp
term ``exp(−ρ/0.02)`` keeps a gradient down to millimetres, where a Gaussian alone is nearly
flat. The effort and action-rate terms penalise torque and chatter. Standing still, spinning in
place or circling near the start lose the reference, which moves on: they score well below a
tracking law (``tests/test_env.py``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from types import ModuleType
from typing import Any

import numpy as np

from ..references import Path, Reference, RefSample, TargetPose
from ..validation import pair, positive

__all__ = [
    "wrap_angle",
    "tracking_errors",
    "tracking_reward",
    "to_body_frame",
    "RewardWeights",
    "Task",
    "TrackingTask",
    "PathFollowingTask",
    "ParkingTask",
    "TASKS",
    "LOOKAHEAD_TIMES",
    "MAX_PATH_SPEED",
]

#: look-ahead horizons of the reference in the "task" observation [s]
LOOKAHEAD_TIMES = (0.25, 0.5, 1.0)
#: the fastest path-following speed ``path_speed`` [m/s] (10 x the nominal top speed of
#: nh_envs.dynamics.bounds)
MAX_PATH_SPEED = 100.0
_TWO_PI = 2.0 * math.pi


def wrap_angle(a: Any, m: ModuleType = np) -> Any:
    """Wrap to (−π, π] (floats with ``math``, arrays with ``numpy``)."""
    if m is math:
        w = math.fmod(a + math.pi, _TWO_PI)
        if w <= 0.0:
            w += _TWO_PI
        return w - math.pi
    return math.pi - np.mod(math.pi - np.asarray(a), _TWO_PI)


def to_body_frame(dx: Any, dy: Any, th: Any, m: ModuleType = np) -> tuple[Any, Any]:
    """World offset ``(dx, dy)`` expressed in the robot frame of heading ``θ``."""
    return rotate_to_body(dx, dy, m.cos(th), m.sin(th))


def rotate_to_body(dx: Any, dy: Any, c: Any, s: Any) -> tuple[Any, Any]:
    """:func:`to_body_frame` with ``cos θ, sin θ`` already known."""
    return c * dx + s * dy, -s * dx + c * dy


def tracking_errors(
    x: Any, y: Any, th: Any, xr: Any, yr: Any, thr: Any, m: ModuleType = np
) -> tuple[Any, Any, Any]:
    """Kanayama's robot-frame error ``(e1, e2, e3)`` (Fierro & Lewis (1997), eq. (19);
    docs/controllers.md, "1. Kanayama kinematic tracking law")."""
    e1, e2 = to_body_frame(xr - x, yr - y, th, m)
    return e1, e2, wrap_angle(thr - th, m)


@dataclass(frozen=True, slots=True)
class RewardWeights:
    """Weights and scales of the shaped reward (module docstring)."""

    gauss: float = 0.4  # w_g
    sharp: float = 0.4  # w_s
    heading: float = 0.2  # w_h
    speed: float = 0.0  # w_v (path following)
    sigma: float = 0.1  # σ [m]
    sharp_scale: float = 0.02  # λ [m]
    sigma_heading: float = 0.2  # σ_h [rad]
    sigma_speed: float = 0.1  # σ_v [m/s]
    effort: float = 0.05  # weight of |a|²/2
    rate: float = 0.1  # weight of |a − a_prev|²/2

    def __post_init__(self) -> None:
        for name in self.__slots__:  # type: ignore[attr-defined]
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"RewardWeights.{name} must be finite and >= 0, got {v!r}")


def tracking_reward(
    rho: Any,
    e_h: Any,
    action: Sequence[Any],
    prev_action: Sequence[Any],
    weights: RewardWeights,
    m: ModuleType = np,
    dv: Any = 0.0,
) -> Any:
    """The shaped, bounded reward of the module docstring, of the distance ``rho`` [m], the
    heading error ``e_h`` [rad], the action ``(aR, aL)`` and the previous one, and the speed
    error ``dv`` [m/s] (path following)."""
    w = weights
    a_r, a_l = action[0], action[1]
    r = (
        w.gauss * m.exp(-((rho / w.sigma) ** 2))
        + w.sharp * m.exp(-rho / w.sharp_scale)
        + w.heading * m.exp(-((e_h / w.sigma_heading) ** 2))
    )
    if w.speed:
        r = r + w.speed * m.exp(-((dv / w.sigma_speed) ** 2))
    da_r, da_l = a_r - prev_action[0], a_l - prev_action[1]
    return r - 0.5 * w.effort * (a_r * a_r + a_l * a_l) - 0.5 * w.rate * (da_r * da_r + da_l * da_l)


@dataclass
class TaskOut:
    """What a task computes at one instant (components: floats or arrays)."""

    ref: RefSample  # the reference sample published in the measurement
    extras: list[Any]  # task-specific measurement fields (``Task.measurement_extras``)
    obs: list[Any]  # the task observation, without the previous action
    pos_err: Any  # distance used by metrics [m]
    head_err: Any  # heading error used by metrics [rad]
    reward_rho: Any  # distance that the reward reads [m]
    dv: Any  # speed error (path following), else 0


def _pose_errors(
    ref: RefSample, pose: Sequence[Any], velocity: Sequence[Any], m: ModuleType
) -> tuple[TaskOut, Any, Any]:
    """The tracking errors of ``pose = (x, y, θ)`` to the sample ``ref``
    (:func:`tracking_errors`, with ``cos θ``, ``sin θ`` computed once) as the
    :class:`TaskOut` of tracking and parking: observation ``[e1, e2, sin e3, cos e3, v, ω]``,
    distance ``‖(e1, e2)‖`` and heading error ``e3``; and ``cos θ``, ``sin θ``."""
    x, y, th = pose
    c, s = m.cos(th), m.sin(th)
    e1, e2 = rotate_to_body(ref.x - x, ref.y - y, c, s)
    e3 = wrap_angle(ref.theta - th, m)
    dist = m.sqrt(e1 * e1 + e2 * e2)
    obs = [e1, e2, m.sin(e3), m.cos(e3), velocity[0], velocity[1]]
    return TaskOut(ref, [], obs, dist, e3, dist, 0.0), c, s


class Task:
    """Base class. A task instance is immutable apart from ``memory`` (per-episode state)."""

    name: str = ""
    observation_names: tuple[str, ...] = ()
    measurement_extras: tuple[str, ...] = ()
    weights = RewardWeights()

    def __init__(self, max_error: float) -> None:
        if not (math.isfinite(max_error) and max_error > 0):
            raise ValueError(f"max_error must be > 0 [m], got {max_error!r}")
        self.max_error = float(max_error)

    # the start of an episode: pose and velocity of the reference (before any offset)
    def start_pose(self) -> tuple[float, float, float]:
        raise NotImplementedError

    def new_memory(self, x: float, y: float) -> list[float]:
        """Per-episode memory (path following keeps the last arclength)."""
        return []

    def evaluate(
        self, t: Any, pose: Sequence[Any], velocity: Sequence[Any], mem: Any, m: ModuleType
    ) -> TaskOut:
        """The task at time ``t`` [s] of a robot at ``pose = (x, y, θ)`` moving at
        ``velocity = (v, ω, ...)`` (the body velocity first): its reference sample, errors,
        observation and reward distance. ``mem`` is the episode's memory (updated in place)."""
        raise NotImplementedError

    def lost(self, rho: Any) -> Any:
        """Termination: the robot lost the reference (the reward's distance ``ρ`` [m] above
        ``max_error``; a float or an ``(N,)`` array)."""
        return rho > self.max_error

    def finished(self, mem: Any, m: ModuleType) -> Any:
        """Truncation beside the time limit (path following: the end of an open path)."""
        return False


class TrackingTask(Task):
    """Time-indexed trajectory tracking of a :class:`~nh_envs.references.Reference`."""

    name = "tracking"
    observation_names = (
        "e1",
        "e2",
        "sin_e3",
        "cos_e3",
        "v",
        "omega",
        "ref_v",
        "ref_omega",
        "ref_dv",
        "ref_domega",
        *(f"lookahead{i}_{c}" for i in range(len(LOOKAHEAD_TIMES)) for c in ("x", "y")),
    )

    def __init__(self, reference: Reference, max_error: float = 5.0) -> None:
        super().__init__(max_error)
        self.reference = reference

    def start_pose(self) -> tuple[float, float, float]:
        r = self.reference.sample(0.0, math)
        return float(r.x), float(r.y), float(r.theta)

    def evaluate(
        self, t: Any, pose: Sequence[Any], velocity: Sequence[Any], mem: Any, m: ModuleType
    ) -> TaskOut:
        ref = self.reference.sample(t, m)
        out, c, s = _pose_errors(ref, pose, velocity, m)
        obs = out.obs
        obs += (ref.v, ref.omega, ref.dv, ref.domega)
        x, y = pose[0], pose[1]
        for h in LOOKAHEAD_TIMES:
            px, py = self.reference.position(t + h, m)
            bx, by = rotate_to_body(px - x, py - y, c, s)
            obs.append(bx)
            obs.append(by)
        return out


class ParkingTask(Task):
    """Point stabilisation to a target pose (Fierro & Lewis (1997), §4.2)."""

    name = "parking"
    observation_names = ("target_x", "target_y", "sin_e3", "cos_e3", "v", "omega")

    def __init__(self, target: TargetPose, max_error: float = 10.0) -> None:
        super().__init__(max_error)
        self.target = target

    def start_pose(self) -> tuple[float, float, float]:
        return float(self.target.x), float(self.target.y), float(self.target.theta)

    def evaluate(
        self, t: Any, pose: Sequence[Any], velocity: Sequence[Any], mem: Any, m: ModuleType
    ) -> TaskOut:
        return _pose_errors(self.target.sample(t, m), pose, velocity, m)[0]


class PathFollowingTask(Task):
    """Follow a geometric path at a desired speed profile ``v*(t)`` (LAJD (2021), §2.1).

    ``speed`` is a constant [m/s] or a pair ``(v0, v1)`` ramped linearly over ``duration``
    (LAJD (2021), §4's rising speed). The published reference is the closest path point, with
    ``v_r = v*``, ``ω_r = κ v*``, ``v̇_r = dv*/dt``, ``ω̇_r = κ' v*² + κ v̇*``, ``ω̈_r = 0`` (the
    path controller does not use it).
    """

    name = "path_following"
    observation_names = (
        "d",
        "sin_alpha",
        "cos_alpha",
        "kappa",
        "v",
        "omega",
        "v_desired",
        "dv_desired",
        *(f"lookahead{i}_{c}" for i in range(len(LOOKAHEAD_TIMES)) for c in ("x", "y")),
    )
    measurement_extras = ("path_s", "path_d", "path_alpha", "path_kappa", "path_dkappa")
    weights = RewardWeights(gauss=0.35, sharp=0.3, heading=0.15, speed=0.2)

    def __init__(
        self,
        path: Path,
        speed: float | tuple[float, float],
        duration: float,
        max_error: float = 3.0,
    ) -> None:
        super().__init__(max_error)
        self.path = path
        self.v0, self.v1 = pair(
            "path_speed",
            speed,
            broadcast=True,
            lo=0.0,
            lo_open=True,
            hi=MAX_PATH_SPEED,
            what=f"(v0, v1) in (0, {MAX_PATH_SPEED:g}] m/s",
        )
        self.ramp = (self.v1 - self.v0) / positive("duration", duration, unit="s")

    def start_pose(self) -> tuple[float, float, float]:
        p = self.path.sample_s(0.0, math)
        return float(p.x), float(p.y), float(p.theta)

    def new_memory(self, x: float, y: float) -> list[float]:
        return [float(self.path.project(x, y, None).s)]

    def desired_speed(self, t: Any) -> tuple[Any, Any]:
        """``(v*, dv*/dt)`` at time ``t``."""
        return self.v0 + self.ramp * t, self.ramp + 0.0 * t

    def evaluate(
        self, t: Any, pose: Sequence[Any], velocity: Sequence[Any], mem: Any, m: ModuleType
    ) -> TaskOut:
        x, y, th = pose
        v, omega = velocity[0], velocity[1]
        if m is math:
            p = self.path.project(x, y, mem[0])
            mem[0] = p.s
        else:  # arrays: one batched Newton projection, memory is a (N,) array
            p = self.path.project(x, y, np.asarray(mem, dtype=float), np)
            mem[:] = p.s
        s, d = p.s, p.d
        alpha = wrap_angle(th - p.theta, m)
        vs, dvs = self.desired_speed(t)
        ref = RefSample(
            x=p.x,
            y=p.y,
            theta=p.theta,
            v=vs,
            omega=p.kappa * vs,
            dv=dvs,
            domega=p.dkappa_ds * vs * vs + p.kappa * dvs,
            ddomega=0.0 * vs,
        )
        obs = [d, m.sin(alpha), m.cos(alpha), p.kappa, v, omega, vs, dvs]
        for h in LOOKAHEAD_TIMES:
            q = self.path.sample_s(s + vs * h, m)
            bx, by = to_body_frame(q.x - x, q.y - y, th, m)
            obs.append(bx)
            obs.append(by)
        extras = [s, d, alpha, p.kappa, p.dkappa_ds]
        return TaskOut(
            ref,
            extras,
            obs,
            abs(d) if m is math else np.abs(d),
            alpha,
            abs(d) if m is math else np.abs(d),
            v - vs,
        )

    def finished(self, mem: Any, m: ModuleType) -> Any:
        if self.path.closed:
            return False
        end = self.path.length - 1e-6
        return mem[0] >= end if m is math else np.asarray(mem) >= end


TASKS: dict[str, type[Task]] = {
    "tracking": TrackingTask,
    "path_following": PathFollowingTask,
    "parking": ParkingTask,
}
