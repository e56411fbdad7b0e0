"""Feasibility of a reference: can the rigid model follow it exactly within its torque limit?

docs/models.md, section "References". :meth:`Reference.feasibility
<nh_envs.references.base.Reference.feasibility>` samples the reference on a time grid and
gets the wheel torques it needs from :func:`nh_envs.dynamics.rigid.inverse_dynamics`
(friction included) into a :class:`Feasibility`; :func:`check_feasible` also warns when the
reference is infeasible.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Protocol

if TYPE_CHECKING:
    from ..params import RobotParams


class _Checkable(Protocol):
    """What :func:`check_feasible` needs of a reference (a :class:`Reference`)."""

    def feasibility(self, robot: Any, *args: Any, **kwargs: Any) -> Feasibility: ...


__all__ = ["Feasibility", "check_feasible"]


@dataclass(frozen=True, slots=True)
class Feasibility:
    """Whether the rigid model can follow a reference exactly (docs/models.md "References").

    ``max_torque`` is the largest ``|τ_i|`` that :func:`~nh_envs.dynamics.rigid.inverse_dynamics`
    needs along the reference (friction included), ``torque_limit`` the robot's.
    """

    feasible: bool
    max_speed: float  # max |v_r| [m/s]
    max_yaw_rate: float  # max |ω_r| [rad/s]
    max_torque: float  # max |τ_i| required [N m]
    torque_limit: float  # the robot's per-wheel limit [N m]
    message: str

    def __bool__(self) -> bool:
        return self.feasible


def check_feasible(reference: _Checkable, robot: str | RobotParams, **options: Any) -> Feasibility:
    """:meth:`Reference.feasibility <nh_envs.references.base.Reference.feasibility>` (its
    keyword ``options``: ``duration``, ``dt``, ``max_speed``, ``max_yaw_rate``, with its
    defaults), warning (``UserWarning``) when infeasible."""
    res = reference.feasibility(robot, **options)
    if not res.feasible:
        warnings.warn(f"infeasible reference: {res.message}", UserWarning, stacklevel=2)
    return res
