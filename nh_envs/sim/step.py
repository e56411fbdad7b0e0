"""The one step core of the single and the vector env.

Both envs hold an :class:`EpisodeState` (floats in the single env, ``(N,)`` arrays and an
``(N, d)`` plant state in the vector env) and the episode's :class:`EpisodeConstants`, and run
one step the same way:

1. :func:`actuate`: the action (or, with ``action_delay``, the previous one) times the nominal
   torque limit, saturated at the true robot's limit, and the disturbance ``τ_d(t)``: the
   torques the plant applies (docs/models.md, "Actuation");
2. the plant advances its state with them (:meth:`Plant.advance_scalar
   <nh_envs.dynamics.plant.Plant.advance_scalar>` on a tuple of floats, :meth:`Plant.advance
   <nh_envs.dynamics.plant.Plant.advance>` on the ``(N, d)`` array);
3. the env draws the measurement noise explicitly (:func:`draw_noise`, :func:`draw_noise_rows`:
   nothing here draws from a generator) and :func:`transition` maps the new state's
   :class:`Snapshot` and the noise to the observation columns, the measurement vector, the
   true errors, the reward, the termination and the truncation (floats with ``m = math``,
   ``(N,)`` arrays with ``m = numpy``): :func:`observe` then :func:`outcome`.

The envs only assemble the columns into arrays and handle numerical failures and autoreset.

Numerical failures (one contract for both envs). A step fails when the plant raises
:data:`MATH_ERRORS` (the scalar path's ``math`` functions raise where numpy returns NaN or
inf), when the new state is not valid (:meth:`Plant.is_valid
<nh_envs.dynamics.plant.Plant.is_valid>`: finite and within the physical bounds of
:mod:`nh_envs.dynamics.bounds`), or when the observation or the measurement vector would not be
finite in float32 (:func:`representable`). The episode then ends (terminated) with
``info["numerical_failure"] = True``, reward 0 and the last valid observation. A start
observation that is not finite in float32 is refused (:func:`refuse_start`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from types import ModuleType
from typing import Any, NamedTuple, NoReturn

import numpy as np

from ..dynamics.bounds import FLOAT32_MAX, StateBounds
from ..dynamics.rigid import body_velocity, saturate, saturate_scalar
from ..params import Robot
from .config import EnvConfig
from .tasks import Task, TaskOut, tracking_reward, wrap_angle

__all__ = [
    "MATH_ERRORS",
    "EpisodeState",
    "EpisodeConstants",
    "Snapshot",
    "actuate",
    "draw_noise",
    "draw_noise_rows",
    "refuse_start",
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


class EpisodeState(NamedTuple):
    """What changes from step to step in an episode: floats in the single env; ``(N,)``
    arrays, ``(N, 2)`` action and torque rows and an ``(N, d)`` plant state in the vector env.
    """

    t: Any  # time [s]
    k: Any  # steps taken (int)
    plant: Any  # the plant state: its Plant.State of floats (RigidState ...), or the (N, d) rows
    mem: Any  # the task's memory (path following: the arclength [m]; unused otherwise)
    prev_action: Any  # the last action (aR, aL), fractions of the nominal torque limit
    torque: Any  # the applied (τR, τL) [N m] of the last step (a WheelPair in the single env)


class EpisodeConstants(NamedTuple):
    """What stays fixed during an episode (the vector env: during the batch's life)."""

    task: Task  # the task the step core evaluates (its reference, path or target)
    config: EnvConfig  # the env's validated kwargs
    robot: Robot  # the plant's true robot (RobotParams; in the vector env per-row fields allowed)
    nominal_torque_limit: Any  # τ_max of the nominal robot: the action's unit [N m]
    bounds: StateBounds  # the valid state's bounds (nh_envs.dynamics.bounds)
    # t [s] -> (d_v [N], d_ω [N m]) (the vector env: (N,) times -> (N, 2)); None: no disturbance
    disturbance: Callable[[Any], Any] | None
    collision_terminates: bool  # whether a collision ends the episode


def actuate(
    consts: EpisodeConstants, state: EpisodeState, action: Any, m: ModuleType
) -> tuple[Any, Any]:
    """The torques and the disturbance the plant applies in the step from ``state``.

    The applied action is ``action``, or with ``action_delay`` the previous one (zero at the
    first step); the torque is that fraction of the *nominal* limit, saturated at the *true*
    robot's ``±τ_max`` (the only saturation of the step); the disturbance is
    ``τ_d(t)`` (:mod:`nh_envs.dynamics.disturbance`). ``m = math``: ``action`` a pair of floats,
    returns two pairs; ``m = numpy``: ``(N, 2)`` rows, returns two ``(N, 2)`` arrays.
    """
    lim = consts.nominal_torque_limit
    if m is math:
        if consts.config.action_delay:
            action = state.prev_action if state.k > 0 else (0.0, 0.0)
        torque = saturate_scalar((action[0] * lim, action[1] * lim), consts.robot)
        dist = consts.disturbance(state.t) if consts.disturbance is not None else (0.0, 0.0)
        return torque, dist
    if consts.config.action_delay:
        action = np.where((state.k > 0)[:, None], state.prev_action, 0.0)
    torque = saturate(action * lim, consts.robot)
    dist = consts.disturbance(state.t) if consts.disturbance is not None else None
    return torque, dist


def draw_noise(rng: np.random.Generator) -> list[float]:
    """One state's standard-normal measurement-noise draws ``(x, y, θ, ΩR, ΩL)``."""
    return rng.normal(size=5).tolist()


def draw_noise_rows(
    rngs: Sequence[np.random.Generator], rows: Sequence[int] | None = None
) -> list[np.ndarray]:
    """:func:`draw_noise` per row, each from the row's own generator, as five ``(N,)``
    columns; with ``rows``, only those rows draw (the others' columns are zero and their
    generators untouched)."""
    if rows is None:
        draws = np.array([r.normal(size=5) for r in rngs])
    else:
        draws = np.zeros((len(rngs), 5))
        for i in rows:
            draws[i] = rngs[i].normal(size=5)
    return [draws[:, j] for j in range(5)]


def refuse_start(where: str) -> NoReturn:
    """Refuse a start observation that float32 cannot hold (``where`` names it)."""
    raise ValueError(
        "the start observation is not finite in float32 (check the reference's "
        f"parameters and the start state){where}"
    )


def observe_components(
    task: Task,
    snap: Snapshot,
    pose: tuple[Any, Any, Any],
    meas: Sequence[Any],
    m: ModuleType,
) -> tuple[TaskOut, list[Any]]:
    """The task evaluation and the measurement vector (:mod:`nh_envs.sim.measurement` layout)
    of ``snap`` seen through ``pose`` and ``meas``.

    ``meas`` is the plant's ``(v, ω, ΩR, ΩL, slip_w, slip_R, slip_L)``, already noisy if the
    env adds noise; ``pose`` likewise.
    """
    t, wheel_angles, torque, mem = snap.t, snap.wheel_angles, snap.torque, snap.mem
    x, y, th = pose
    out = task.evaluate(t, pose, meas, mem, m)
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


def observe(
    consts: EpisodeConstants,
    snap: Snapshot,
    noise: Sequence[Any] | None,
    obs_action: tuple[Any, Any],
    m: ModuleType,
) -> tuple[list[Any], list[Any], Errors]:
    """Observation columns, measurement vector and true errors of one state.

    With ``noise`` (the standard-normal draws ``(x, y, θ, ΩR, ΩL)`` of :func:`draw_noise`)
    the measured pose and wheel speeds are perturbed by ``σ`` times the draws, and the
    measured ``(v, ω)`` follow from the measured wheel speeds
    (:func:`~nh_envs.dynamics.rigid.body_velocity`); the errors that the reward and the
    metrics read stay those of the true state. ``obs_action`` is the previous action that the
    "task" observation ends with.
    """
    task, cfg = consts.task, consts.config
    pose, meas = snap.pose, snap.meas
    if noise is None:
        out, mvec = observe_components(task, snap, pose, meas, m)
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
        v_m, w_m = body_velocity(om_r, om_l, consts.robot)
        meas_m = (v_m, w_m, om_r, om_l, *meas[4:])
        out, mvec = observe_components(task, snap, pose_m, meas_m, m)
        true = task.evaluate(snap.t, pose, meas, snap.mem.copy(), m)  # the reward's truth
        errors = (true.reward_rho, true.head_err, true.dv)
    cols = [*out.obs, obs_action[0], obs_action[1]] if cfg.observation == "task" else mvec
    return cols, mvec, errors


def outcome(
    consts: EpisodeConstants,
    errors: Errors,
    action: tuple[Any, Any],
    prev_action: tuple[Any, Any],
    k: Any,
    mem: Any,
    collision: Any,
    *,
    m: ModuleType,
) -> tuple[Any, Any, Any]:
    """``(reward, terminated, truncated)`` after step ``k`` (components or ``(N,)`` arrays).

    The reward is :func:`~nh_envs.sim.tasks.tracking_reward` of the true errors and the
    action's change. Terminated: the robot lost the reference (:meth:`Task.lost`) or, if
    collisions terminate, touched something. Truncated: the time limit or the task's end
    (:meth:`Task.finished`), unless terminated.
    """
    task = consts.task
    rho, e_h, dv = errors
    reward = tracking_reward(rho, e_h, action, prev_action, task.weights, m, dv)
    lost = task.lost(rho)
    done = k >= consts.config.max_steps
    if m is math:
        terminated = bool(lost or (consts.collision_terminates and collision))
        truncated = bool((done or task.finished(mem, m)) and not terminated)
        return float(reward), terminated, truncated
    if consts.collision_terminates and collision is not None:
        lost = lost | collision
    truncated = (done | task.finished(mem, m)) & ~lost
    return reward, lost, truncated


def transition(
    consts: EpisodeConstants,
    snap: Snapshot,
    noise: Sequence[Any] | None,
    k: Any,
    actions: tuple[tuple[Any, Any], tuple[Any, Any]],
    collision: Any,
    *,
    m: ModuleType,
    obs_action: tuple[Any, Any] | None = None,
) -> tuple[list[Any], Any, Any, Any, list[Any], Errors]:
    """One step after the plant: ``(obs columns, reward, terminated, truncated, measurement
    vector, true errors)`` of the new state ``snap`` (observed with ``noise``) reached by step
    ``k``; ``actions`` is ``(this step's action, the previous one)``, and ``obs_action``
    the action the observation ends with (by default this step's; the vector env passes
    its rows' kept actions). See :func:`observe` and :func:`outcome`."""
    action, prev_action = actions
    obs_a = action if obs_action is None else obs_action
    cols, mvec, errors = observe(consts, snap, noise, obs_a, m)
    reward, terminated, truncated = outcome(
        consts, errors, action, prev_action, k, snap.mem, collision, m=m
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
