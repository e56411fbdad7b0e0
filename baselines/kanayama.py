"""Kanayama's kinematic tracking law and the "perfect velocity tracking" torque baseline.

Source
    R. Fierro and F. L. Lewis (1997), "Control of a nonholonomic mobile robot: backstepping
    kinematics into dynamics", J. Robotic Systems 14(3): eqs. (19)-(22) and §5.3 controller 1.
    The law itself is Y. Kanayama et al., "A stable tracking control method for an autonomous
    mobile robot", ICRA 1990. Restated in ``docs/controllers.md`` §1.

Glossary
    ``q = (x, y, θ)``       measured pose of the axle midpoint [m, m, rad]
    ``ν = (v, ω)``          measured body velocities [m/s, rad/s]
    ``q_r, ν_r``            reference pose and velocities ``(v_r, ω_r)``; ``v̇_r, ω̇_r`` their rates
    ``e = (e1, e2, e3)``    robot-frame tracking error (Fierro & Lewis (1997), eq. (19)), from
                            :func:`nh_envs.sim.tasks.tracking_errors`
    ``ν_c = (v_c, ω_c)``    velocity command (eq. (21)); ``ν̇_c`` its time derivative (eq. (22))
    ``k1, k2, k3``          kinematic gains [1/s, 1/m², 1/m]
    ``M̄, C(ν), F(ν), B̄``    reduced dynamics of ``docs/models.md``, "Rigid model" (computed by
                            :func:`nh_envs.dynamics.rigid.inverse_dynamics`)

Laws (pure functions on floats or ``(n,)`` arrays)::

    ė1 =  ω e2 − v + v_r cos e3,  ė2 = −ω e1 + v_r sin e3,  ė3 = ω_r − ω        (eq. (20))
    v_c = v_r cos e3 + k1 e1,     ω_c = ω_r + k2 v_r e2 + k3 v_r sin e3       (eq. (21))
    ν̇_c = [v̇_r cos e3, ω̇_r + k2 v̇_r e2 + k3 v̇_r sin e3]
          + [[k1, 0, −v_r sin e3], [0, k2 v_r, k3 v_r cos e3]] ė                (eq. (22))

Baseline
    ``kinematic_pvt`` (Fierro & Lewis (1997), §5.3 controller 1, "perfect velocity tracking"):
    ``τ = B̄⁻¹ [M̄ ν̇_c + C(ν) ν + F(ν)]`` with the nominal robot and no velocity feedback.
    The wheel-speed form of the same law, tracked by a PI loop per wheel, is
    :mod:`baselines.wheel_pi`; :class:`KanayamaGains` is the base of every gains dataclass that
    runs this law (:mod:`baselines.backstepping`, :mod:`baselines.nn_backstepping`, ...).
"""

from __future__ import annotations

from dataclasses import dataclass
from types import ModuleType
from typing import Any

import numpy as np

from nh_envs.dynamics.rigid import inverse_dynamics
from nh_envs.sim.tasks import tracking_errors
from nh_envs.validation import real_fields

from .base import Baseline, register_baseline
from .measurement import Measured, lib, read_measurement, torque_rows

__all__ = [
    "KanayamaGains",
    "error_rates",
    "velocity_command",
    "velocity_command_rate",
    "kinematic_errors",
    "KinematicPVT",
]


@dataclass(frozen=True, slots=True)
class KanayamaGains:
    """Kinematic gains (Fierro & Lewis (1997), §5.2: ``K = (10, 5, 4)``, chosen there for
    critical damping); the base of the gains of every law built on Kanayama's."""

    k1: float = 10.0  # [1/s]
    k2: float = 5.0  # [1/m^2]
    k3: float = 4.0  # [1/m]

    def __post_init__(self) -> None:
        real_fields(self, positive_only=True, optional=False)


# -- the kinematic law ------------------------------------------------------------------------
def error_rates(
    e1: Any, e2: Any, e3: Any, v: Any, w: Any, vr: Any, wr: Any, m: ModuleType = np
) -> tuple[Any, Any, Any]:
    """ė = (ω e2 − v + v_r cos e3, −ω e1 + v_r sin e3, ω_r − ω)
    (Fierro & Lewis (1997), eq. (20))."""
    return w * e2 - v + vr * m.cos(e3), -w * e1 + vr * m.sin(e3), wr - w


def velocity_command(
    e1: Any, e2: Any, e3: Any, vr: Any, wr: Any, g: KanayamaGains, m: ModuleType = np
) -> tuple[Any, Any]:
    """ν_c = (v_r cos e3 + k1 e1, ω_r + k2 v_r e2 + k3 v_r sin e3)
    (Fierro & Lewis (1997), eq. (21))."""
    return vr * m.cos(e3) + g.k1 * e1, wr + g.k2 * vr * e2 + g.k3 * vr * m.sin(e3)


def velocity_command_rate(
    e1: Any,
    e2: Any,
    e3: Any,
    v: Any,
    w: Any,
    vr: Any,
    wr: Any,
    dvr: Any,
    dwr: Any,
    g: KanayamaGains,
    m: ModuleType = np,
) -> tuple[Any, Any]:
    """ν̇_c in closed form (Fierro & Lewis (1997), eq. (22)), ``ė`` from eq. (20) with the
    measured ``ν``::

    v̇_c = v̇_r cos e3 + k1 ė1 − v_r sin e3 ė3
    ω̇_c = ω̇_r + k2 v̇_r e2 + k3 v̇_r sin e3 + k2 v_r ė2 + k3 v_r cos e3 ė3
    """
    de1, de2, de3 = error_rates(e1, e2, e3, v, w, vr, wr, m)
    s3, c3 = m.sin(e3), m.cos(e3)
    dvc = dvr * c3 + g.k1 * de1 - vr * s3 * de3
    dwc = dwr + g.k2 * dvr * e2 + g.k3 * dvr * s3 + g.k2 * vr * de2 + g.k3 * vr * c3 * de3
    return dvc, dwc


def kinematic_errors(z: Measured) -> tuple[Any, Any, Any]:
    """``(e1, e2, e3)`` of the measurement (Fierro & Lewis (1997), eq. (19), via
    :func:`nh_envs.sim.tasks.tracking_errors`)."""
    return tracking_errors(z.x, z.y, z.theta, z.xr, z.yr, z.thr, lib(z.x))


# -- baseline ---------------------------------------------------------------------------------
@register_baseline("kinematic_pvt")
class KinematicPVT(Baseline):
    """Fierro & Lewis (1997), §5.3 controller 1: ``τ = B̄⁻¹ [M̄ ν̇_c + C(ν) ν + F(ν)]``, no
    velocity feedback.

    The acceleration command is the closed-form derivative of Kanayama's velocity command
    (eq. (22)) with the nominal model; the velocity error ``ν_c − ν`` is never fed back, so
    whatever the nominal model misses (friction, disturbance, the initial ``ν(0) ≠ ν_c(0)``)
    stays in the loop: the paper's "perfect velocity tracking" strawman.
    """

    tasks = ("tracking",)
    Gains = KanayamaGains

    def act(self, obs: np.ndarray, st: dict[str, np.ndarray]) -> np.ndarray:
        z = read_measurement(self, obs)
        m = lib(z.x)
        e1, e2, e3 = kinematic_errors(z)
        dvc, dwc = velocity_command_rate(
            e1, e2, e3, z.v, z.w, z.vr, z.wr, z.dvr, z.dwr, self.gains, m
        )
        tau_r, tau_l = inverse_dynamics(z.v, z.w, dvc, dwc, self.nominal, m=m)
        return torque_rows(tau_r, tau_l)
