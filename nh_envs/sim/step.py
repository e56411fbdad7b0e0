"""The one step core of the single and the vector env.

Both envs advance the plant themselves (the single env on a tuple of floats, the vector env on
an ``(N, d)`` array) and then hand the new state's *components* to the functions below: floats
with ``m = math`` (the single env's fast path), ``(N,)`` arrays with ``m = numpy``. So the
measurement noise, the task's errors and observation, the measurement vector, the reward, the
termination and the truncation are written once:

* :func:`observe` -> the observation columns, the measurement vector and the true errors
  (the reward and the metrics read the true state, the observation the noisy one);
* :func:`outcome` -> ``(reward, terminated, truncated)``;
* :func:`transition` -> both, for one step.

The envs only assemble the columns into arrays, keep per-episode state and handle numerical
failures and autoreset.

Numerical failures (one contract for both envs). A step fails when the plant raises
:data:`MATH_ERRORS` (the scalar path's ``math`` functions raise where numpy returns NaN or
inf), when the new state is not valid (:meth:`Plant.is_valid
<nh_envs.dynamics.plant.Plant.is_valid>`: finite and within the physical bounds of
:mod:`nh_envs.dynamics.bounds`), or when the observation or the measurement vector would not be
finite in float32 (:func:`representable`). The episode then ends (terminated) with
``info["numerical_failure"] = True``, reward 0 and the last valid observation.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from types import ModuleType
from typing import Any, NamedTuple

import numpy as np

from ..dynamics.bounds import FLOAT32_MAX
from ..dynamics.rigid import body_velocity
from .config import EnvConfig
from .tasks import Task, TaskOut, tracking_reward, wrap_angle

__all__ = [
    "MATH_ERRORS",
    "Snapshot",
    "observe_components",
    "observe",
    "outcome",
    "transition",
    "representable",
    "representable_rows",
]

#: what the dynamics raise on the scalar path where numpy would return NaN or inf: ``math``'s
#: domain errors (``ValueError``), ``ZeroDivisionError`` and ``OverflowError``
MATH_ERRORS = (ArithmeticError, ValueError)
_FLOAT32_MAX_SQ = FLOAT32_MAX * FLOAT32_MAX

Errors = tuple[Any, Any, Any]  # (ρ [m], heading error [rad], speed error [m/s])


def observe_components(
    task: Task,
    t: Any,
    pose: tuple[Any, Any, Any],
    meas: Sequence[Any],
    wheel_angles: tuple[Any, Any],
    torque: tuple[Any, Any],
    mem: Any,
    m: ModuleType,
) -> tuple[TaskOut, list[Any]]:
    """The task evaluation and the measurement vector (:mod:`nh_envs.sim.measurement` layout).

    ``meas`` is the plant's ``(v, ω, ΩR, ΩL, slip_w, slip_R, slip_L)``, already noisy if the
    env adds noise; ``pose`` likewise.
    """
    x, y, th = pose
    out = task.evaluate(t, x, y, th, meas[0], meas[1], mem, m)
    ref = out.ref
    measurement = [
        t,
        x,
        y,
        wrap_angle(th, m),
        meas[0],
        meas[1],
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


class Snapshot(NamedTuple):
    """One observed state, as components (floats, or ``(N,)`` arrays for the vector env)."""

    t: Any  # time [s]
    pose: tuple[Any, Any, Any]  # true (x, y, θ) of P0
    meas: Sequence[Any]  # the plant's true (v, ω, ΩR, ΩL, slip_w, slip_R, slip_L)
    wheel_angles: tuple[Any, Any]  # (φR, φL) [rad]
    torque: tuple[Any, Any]  # applied (τR, τL) [N m]
    mem: Any  # the task's per-episode memory (path following: the arclength)
    noise: Sequence[Any] | None  # None, or the standard-normal draws (x, y, θ, ΩR, ΩL)


def observe(
    task: Task,
    cfg: EnvConfig,
    robot: Any,
    snap: Snapshot,
    obs_action: tuple[Any, Any],
    m: ModuleType,
) -> tuple[list[Any], list[Any], Errors]:
    """Observation columns, measurement vector and true errors of one state.

    With ``snap.noise`` the measured pose and wheel speeds are perturbed by ``σ`` times the
    draws, and the measured ``(v, ω)`` follow from the measured wheel speeds
    (:func:`~nh_envs.dynamics.rigid.body_velocity`); the errors that the reward and the
    metrics read stay those of the true state. ``obs_action`` is the previous action that the
    "task" observation ends with.
    """
    t, pose, meas, angles, torque, mem, noise = snap
    if noise is None:
        out, mvec = observe_components(task, t, pose, meas, angles, torque, mem, m)
        errors = (out.reward_rho, out.head_err, out.dv)
    else:
        sp, sw = cfg.noise_pose, cfg.noise_wheel
        pose_m = (
            pose[0] + noise[0] * sp[0],
            pose[1] + noise[1] * sp[1],
            pose[2] + noise[2] * sp[2],
        )
        om_r = meas[2] + noise[3] * sw
        om_l = meas[3] + noise[4] * sw
        v_m, w_m = body_velocity(om_r, om_l, robot)
        meas_m = (v_m, w_m, om_r, om_l, *meas[4:])
        out, mvec = observe_components(task, t, pose_m, meas_m, angles, torque, mem, m)
        true = task.evaluate(t, *pose, meas[0], meas[1], mem.copy(), m)  # the reward's truth
        errors = (true.reward_rho, true.head_err, true.dv)
    cols = [*out.obs, obs_action[0], obs_action[1]] if cfg.observation == "task" else mvec
    return cols, mvec, errors


def outcome(
    task: Task,
    errors: Errors,
    action: tuple[Any, Any],
    prev_action: tuple[Any, Any],
    k: Any,
    mem: Any,
    max_steps: int,
    collision: Any,
    collision_terminates: bool,
    m: ModuleType,
) -> tuple[Any, Any, Any]:
    """``(reward, terminated, truncated)`` after step ``k`` (components or ``(N,)`` arrays).

    Terminated: the robot lost the reference (:meth:`Task.lost`) or, if collisions terminate,
    touched something. Truncated: the time limit or the task's end (:meth:`Task.finished`),
    unless terminated.
    """
    rho, e_h, dv = errors
    reward = tracking_reward(
        rho, e_h, action[0], action[1], prev_action[0], prev_action[1], task.weights, m, dv
    )
    lost = task.lost(rho)
    done = k >= max_steps
    if m is math:
        terminated = bool(lost or (collision_terminates and collision))
        truncated = bool((done or task.finished(mem, m)) and not terminated)
        return float(reward), terminated, truncated
    if collision_terminates and collision is not None:
        lost = lost | collision
    truncated = (done | task.finished(mem, m)) & ~lost
    return reward, lost, truncated


def transition(
    task: Task,
    cfg: EnvConfig,
    robot: Any,
    snap: Snapshot,
    k: Any,
    action: tuple[Any, Any],
    prev_action: tuple[Any, Any],
    obs_action: tuple[Any, Any],
    collision: Any,
    collision_terminates: bool,
    m: ModuleType,
) -> tuple[list[Any], Any, Any, Any, list[Any], Errors]:
    """One step after the plant: ``(obs columns, reward, terminated, truncated, measurement
    vector, true errors)`` of the new state ``snap`` reached by step ``k`` with ``action``
    (see :func:`observe` and :func:`outcome`)."""
    cols, mvec, errors = observe(task, cfg, robot, snap, obs_action, m)
    reward, terminated, truncated = outcome(
        task,
        errors,
        action,
        prev_action,
        k,
        snap.mem,
        cfg.max_steps,
        collision,
        collision_terminates,
        m,
    )
    return cols, reward, terminated, truncated, mvec, errors


def representable(cols: Sequence[Any], mvec: Sequence[Any]) -> bool:
    """Whether the observation columns and the measurement vector of one state are finite in
    float32: the Euclidean norm of both together is at most float32's largest value (which
    implies every entry is; NaN and inf fail). One ``math.hypot`` over the floats (scaled, it
    never overflows itself): cheap on the single env's fast path."""
    norm = math.hypot(*cols, *mvec) if mvec is not cols else math.hypot(*cols)
    return norm <= FLOAT32_MAX


def representable_rows(obs: np.ndarray, mvec: np.ndarray) -> np.ndarray:
    """:func:`representable` per row of the ``(N, d)`` float64 observation and measurement
    arrays (the vector env): the squared norm against float32's largest value squared (which
    float64 holds; a row whose squares overflow is beyond it anyway). Rows of NaN or inf may
    warn: the vector env calls it under ``np.errstate(all="ignore")``."""
    sq = np.einsum("ij,ij->i", obs, obs)
    if mvec is not obs:
        sq += np.einsum("ij,ij->i", mvec, mvec)
    return sq <= _FLOAT32_MAX_SQ
