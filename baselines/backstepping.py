"""Backstepping computed torque: Kanayama's kinematics backstepped into the dynamics.

Source
    R. Fierro and F. L. Lewis (1997), "Control of a nonholonomic mobile robot: backstepping
    kinematics into dynamics", J. Robotic Systems 14(3): §3, eqs. (21)-(25), Theorem 3.1;
    Lyapunov function eq. (28). Restated in ``docs/controllers.md`` §2.

Glossary
    ``e = (e1, e2, e3)``   robot-frame tracking error (eq. (19))
    ``ν = (v, ω)``         measured body velocities; ``ν_c``, ``ν̇_c`` Kanayama's velocity
                           command and its closed-form rate (eqs. (21)-(22),
                           :mod:`baselines.kanayama`)
    ``e_c = ν_c − ν``      velocity tracking error (eq. (26) with the opposite sign)
    ``u``                  acceleration command (eq. (24))
    ``k1, k2, k3``         kinematic gains; ``K4 = k4 I`` velocity gain [1/s] (eq. (25))
    ``M̄, C(ν), F(ν), B̄``   reduced dynamics of ``docs/models.md``, "Rigid model", *nominal*
                           parameters (the plant's true ones with ``oracle=True``, the paper's
                           "complete knowledge")

Law::

    u = ν̇_c + K4 (ν_c − ν)                                  (eq. (24), K4 = k4 I eq. (25))
    τ = B̄⁻¹ [M̄ u + C(ν) ν + F(ν)]                           (eq. (15) with eq. (11))

The torque is :func:`nh_envs.dynamics.rigid.inverse_dynamics` at ``ν̇ = u`` (one formula, one
place). With unmodelled friction ``F_v`` the steady state keeps ``e_c = F_v/(M̄₁₁ k4)`` and hence
``e1 = F_v/(M̄₁₁ k4 k1)``: the paper's "steady-state error" (§5.3).

Gains: Fierro & Lewis (1997), §5.2, ``k = (10, 5, 4)``, ``K4 = diag(25, 25)``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from nh_envs.dynamics.rigid import inverse_dynamics

from .base import Baseline, register_baseline
from .kanayama import KanayamaGains, kinematic_errors, velocity_command, velocity_command_rate
from .measurement import Measured, lib, read_measurement, torque_rows

__all__ = [
    "BacksteppingGains",
    "command_and_rate",
    "acceleration_command",
    "backstepping_law",
    "Backstepping",
]


@dataclass(frozen=True, slots=True)
class BacksteppingGains(KanayamaGains):
    """Fierro & Lewis (1997), §5.2: ``K = (10, 5, 4)``, ``K4 = diag(25, 25)``."""

    k4: float = 25.0  # velocity-loop gain K4 = k4 I [1/s]


def command_and_rate(z: Measured, g: KanayamaGains) -> tuple[Any, Any, Any, Any]:
    """``(v_c, ω_c, v̇_c, ω̇_c)`` of Kanayama's law (Fierro & Lewis (1997), eqs. (21)-(22)) for
    the measurement ``z`` (whose reference may be a virtual one: :mod:`baselines.stabilization`).
    """
    m = lib(z.x)
    e1, e2, e3 = kinematic_errors(z)
    vc, wc = velocity_command(e1, e2, e3, z.vr, z.wr, g, m)
    dvc, dwc = velocity_command_rate(e1, e2, e3, z.v, z.w, z.vr, z.wr, z.dvr, z.dwr, g, m)
    return vc, wc, dvc, dwc


def acceleration_command(
    vc: Any, wc: Any, dvc: Any, dwc: Any, v: Any, w: Any, k4: float
) -> tuple[Any, Any]:
    """u = ν̇_c + K4 (ν_c − ν), K4 = k4 I  (Fierro & Lewis (1997), eqs. (24)-(25))."""
    return dvc + k4 * (vc - v), dwc + k4 * (wc - w)


def backstepping_law(
    v: Any, w: Any, vc: Any, wc: Any, dvc: Any, dwc: Any, k4: float, p: Any
) -> tuple[Any, Any]:
    """τ = B̄⁻¹ [M̄ u + C(ν) ν + F(ν)] with the robot ``p`` the controller believes
    (Fierro & Lewis (1997), eq. (15))."""
    ud, wd = acceleration_command(vc, wc, dvc, dwc, v, w, k4)
    return inverse_dynamics(v, w, ud, wd, p, m=lib(v))


@register_baseline("backstepping")
class Backstepping(Baseline):
    """Fierro & Lewis (1997), §3 backstepping computed torque (Theorem 3.1), nominal model.

    ``oracle=True`` builds it on the env's ``true_robot`` (mass/inertia mismatch and friction
    included): the paper's "complete knowledge of the dynamics". The bounded disturbance ``τ_d``
    is never known.
    """

    tasks = ("tracking",)
    Gains = BacksteppingGains
    supports_oracle = True

    def act(self, obs: np.ndarray, st: dict[str, np.ndarray]) -> np.ndarray:
        z = read_measurement(self, obs)
        vc, wc, dvc, dwc = command_and_rate(z, self.gains)
        tau_r, tau_l = backstepping_law(z.v, z.w, vc, wc, dvc, dwc, self.gains.k4, self.nominal)
        return torque_rows(tau_r, tau_l)
