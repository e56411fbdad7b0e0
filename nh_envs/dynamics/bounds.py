"""The physical bounds of a plant state: what a *valid* state is (the numerical-failure contract).

A plant step that produces an invalid state ends the episode with
``info["numerical_failure"] = True`` and the last valid observation (:mod:`nh_envs.env`,
:mod:`nh_envs.vector`); a start state must be valid, or ``reset`` refuses it. A state is valid
when every component is finite and

* the position of P0 stays within ``|x|, |y| ≤`` :data:`POSITION_BOUND` (1e6 m);
* every body speed (rigid ``v``; flexible and pymunk ``u`` and the lateral ``w``) stays within
  ``|v| ≤ SPEED_FACTOR · v_top`` (1e3 × the robot's top speed);
* the yaw rate within ``|ω| ≤ SPEED_FACTOR · v_top / b`` (the top speed turned into a spin:
  the wheels at ``± v_top``);
* the wheel spin rates within ``|Ω_i| ≤ 2 · SPEED_FACTOR · v_top / r`` (the rigid plant's
  ``|v ± bω| / r`` at both limits, so on the rigid plant it follows from the two above).

The **top speed** of a robot is where the viscous shaft friction balances the torque limit,
``r · τ_max / c_v`` (the steady state of both wheels at full torque), capped at
:data:`NOMINAL_TOP_SPEED` (10 m/s); a robot without viscous friction has the nominal top speed.
The disturbance is not counted: a disturbance that drives the robot beyond the bounds ends the
episode like a diverging integrator. Angles (θ, φR, φL) need only be finite.

The bounds are generous (a thousand times what the robot can do), so no healthy episode comes
near them; what crosses them is a diverging integrator (e.g. the explicit rigid step at a
viscous friction far beyond its stability limit), a state that would overflow float32 in the
observation, or a model run far outside its validity.
"""

from __future__ import annotations

import functools
from typing import Any, NamedTuple

import numpy as np

from ..params import Robot

__all__ = [
    "POSITION_BOUND",
    "NOMINAL_TOP_SPEED",
    "SPEED_FACTOR",
    "FLOAT32_MAX",
    "StateBounds",
    "top_speed",
    "state_bounds",
    "HEADING_BOUND",
    "STATE_KINDS",
    "limit_row",
    "check_start",
]

#: |x|, |y| of a valid state and of a start pose [m]
POSITION_BOUND = 1e6
#: the top speed of a robot without viscous friction, and the cap of every top speed [m/s]
NOMINAL_TOP_SPEED = 10.0
#: a valid state's speeds are within this factor of the robot's top speed [-]
SPEED_FACTOR = 1e3
#: the largest finite float32: the observation is cast to float32
FLOAT32_MAX = float(np.finfo(np.float32).max)


class StateBounds(NamedTuple):
    """The bounds of a valid state (module docstring); floats, or ``(N,)`` arrays per row."""

    position: Any  # |x|, |y| [m]
    speed: Any  # |v|, |u|, |w| [m/s]
    yaw_rate: Any  # |ω| [rad/s]
    wheel_speed: Any  # |Ω_i| [rad/s]


#: what a state component can be: each kind has its bound ("angle": only finite)
STATE_KINDS = ("position", "angle", "speed", "yaw_rate", "wheel_speed")
_FLOAT64_MAX = float(np.finfo(np.float64).max)


def limit_row(bounds: StateBounds, kinds: tuple[str, ...]) -> np.ndarray:
    """The bound of each state component, by its kind (:data:`STATE_KINDS`): ``(d,)``, or
    ``(N, d)`` for bounds per row. A state is valid iff ``|s| <= limit_row`` component-wise:
    the angles' limit is float64's largest value, so they need only be finite (NaN fails every
    comparison)."""
    if not any(isinstance(c, np.ndarray) for c in bounds):
        return _limit_row_of_floats(bounds, kinds)
    by_kind = _by_kind(bounds)
    return np.stack(np.broadcast_arrays(*(by_kind[k] for k in kinds)), axis=-1)


def _by_kind(bounds: StateBounds) -> dict[str, Any]:
    return {
        "position": bounds.position,
        "angle": _FLOAT64_MAX,
        "speed": bounds.speed,
        "yaw_rate": bounds.yaw_rate,
        "wheel_speed": bounds.wheel_speed,
    }


@functools.lru_cache(maxsize=64)
def _limit_row_of_floats(bounds: StateBounds, kinds: tuple[str, ...]) -> np.ndarray:
    """:func:`limit_row` of float bounds, cached (the vector env asks every step); read-only."""
    by_kind = _by_kind(bounds)
    row = np.array([by_kind[k] for k in kinds], dtype=float)
    row.flags.writeable = False
    return row


def top_speed(robot: Robot) -> Any:
    """``min(r τ_max / c_v, NOMINAL_TOP_SPEED)`` [m/s], the nominal top speed when ``c_v = 0``
    (a ``RobotParams``, or ``BatchedRobotParams`` for one value per row)."""
    cv = robot.viscous_friction
    if isinstance(cv, np.ndarray):
        with np.errstate(divide="ignore"):
            balance = np.where(cv > 0, robot.wheel_radius * robot.torque_limit / cv, np.inf)
        return np.minimum(balance, NOMINAL_TOP_SPEED)
    if cv > 0:
        return min(robot.wheel_radius * robot.torque_limit / cv, NOMINAL_TOP_SPEED)
    return NOMINAL_TOP_SPEED


def state_bounds(robot: Robot) -> StateBounds:
    """The :class:`StateBounds` of a robot (module docstring)."""
    speed = SPEED_FACTOR * top_speed(robot)
    return StateBounds(
        POSITION_BOUND,
        speed,
        speed / robot.half_track,
        2.0 * speed / robot.wheel_radius,
    )


#: |θ| of a start pose [rad] (a heading is an angle: larger values only lose precision)
HEADING_BOUND = 1e6


def check_start(
    pose: tuple[float, float, float],
    velocity: tuple[float, float],
    robot: Robot,
    *,
    pose_name: str = "pose",
    velocity_name: str = "velocity",
) -> None:
    """Refuse a start state that is not valid (``ValueError`` naming the input): ``|x|, |y| ≤``
    :data:`POSITION_BOUND`, ``|θ| ≤`` :data:`HEADING_BOUND`, and the body velocity
    ``(v, ω)`` within the robot's :class:`StateBounds` (``|v| ≤`` speed, ``|ω| ≤`` yaw rate:
    then the wheel speeds of a no-slip start are within theirs)."""
    x, y, th = pose
    if not (abs(x) <= POSITION_BOUND and abs(y) <= POSITION_BOUND and abs(th) <= HEADING_BOUND):
        raise ValueError(
            f"{pose_name} must have |x|, |y| <= {POSITION_BOUND:g} m and |θ| <= "
            f"{HEADING_BOUND:g} rad, got {tuple(pose)!r}"
        )
    b = state_bounds(robot)
    v, w = velocity
    if not (abs(v) <= b.speed and abs(w) <= b.yaw_rate):
        raise ValueError(
            f"{velocity_name} must have |v| <= {b.speed:.4g} m/s and |ω| <= {b.yaw_rate:.4g} "
            f"rad/s ({SPEED_FACTOR:g} x the top speed of robot {getattr(robot, 'name', '')!r}, "
            f"see nh_envs.dynamics.bounds), got {tuple(velocity)!r}"
        )
