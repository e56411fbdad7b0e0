"""The inputs a plant holds over a step: the wheel torques and the generalised disturbance;
the wheel pair by name.

Every model function of :mod:`nh_envs.dynamics` (rigid, flexible, the pymunk plant's tyre)
takes them as one value, :class:`Inputs`, held over the step (zero-order hold).
"""

from __future__ import annotations

from collections import namedtuple
from typing import Any, NamedTuple

__all__ = ["Inputs", "WheelPair", "SHARED_STATE_FIELDS", "state_tuple"]


class Inputs(NamedTuple):
    """``(τR, τL, d_v, d_ω)``, floats or ``(N,)`` arrays: the wheel torques and the
    generalised disturbance τ_d of Fierro & Lewis (1997), eq. (11), held over a step.

    Torques are saturated (``rigid.saturate``) where a function says so. A plain 4-tuple in
    this order is accepted wherever an :class:`Inputs` is (the single env's fast path passes
    one).
    """

    tau_r: Any  # right wheel torque τR [N m]
    tau_l: Any  # left wheel torque τL [N m]
    d_v: Any = 0.0  # disturbance force along the heading d_v [N]
    d_w: Any = 0.0  # disturbance yaw moment d_ω [N m]


class WheelPair(NamedTuple):
    """A quantity per wheel, right then left: torques ``(τR, τL)`` [N m], wheel speeds
    ``(ΩR, ΩL)`` [rad/s] or action fractions; floats or ``(N,)`` arrays."""

    right: Any
    left: Any


#: the components every plant's state starts with: the pose of the axle midpoint P0
#: ``(x [m], y [m], θ [rad])`` and the wheel angles ``(φR, φL)`` [rad]
SHARED_STATE_FIELDS = ("x", "y", "theta", "phi_r", "phi_l")


def state_tuple(name: str, velocity_fields: tuple[str, ...], module: str, doc: str) -> Any:
    """A plant's state by name: a named tuple of :data:`SHARED_STATE_FIELDS` then the plant's
    own ``velocity_fields``; floats (the single env) or ``(N,)`` arrays (the columns of an
    ``(N, d)`` batch, ``State._make(rows.T)``). ``module``: where it lives (for pickling)."""
    cls = namedtuple(name, (*SHARED_STATE_FIELDS, *velocity_fields), module=module)  # type: ignore[misc]
    cls.__doc__ = doc
    return cls
