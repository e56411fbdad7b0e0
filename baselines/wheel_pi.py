"""Kanayama's law in wheel-speed form, tracked by one PI loop per wheel (Lang 2013).

Source
    X. Lang (2013), "A trajectory tracking controller design for a nonholonomic mobile robot",
    ECE517 course report: "Kinematic Model and Controller Design" (Kanayama's law in wheel-speed
    form; the motor layer of a Pioneer is a wheel-speed loop, not reachable by torque).
    The velocity command is Fierro & Lewis (1997), eq. (21) (:mod:`baselines.kanayama`).
    Restated in ``docs/controllers.md`` §1.

Glossary
    ``ν_c = (v_c, ω_c)``    Kanayama's velocity command
                            (:func:`baselines.kanayama.velocity_command`)
    ``r, b``                wheel radius and half track the controller believes [m]
    ``φ̇_i, φ̇_i,c``          measured and commanded wheel spin rates [rad/s]
    ``J``                   diagonal of the nominal wheel-space inertia [kg m²]
                            (:func:`nh_envs.dynamics.rigid.wheel_space_inertia`)
    ``λ, ζ``                closed-loop bandwidth [rad/s] and damping [-] of each wheel loop
    ``K_p, K_i``            wheel-speed PI gains [N m s/rad, N m/rad]

Law::

    φ̇_R,c = (v_c + b ω_c)/r,   φ̇_L,c = (v_c − b ω_c)/r     (Lang (2013), wheel-speed form)
    τ_i = K_p (φ̇_i,c − φ̇_i) + K_i ∫ (φ̇_i,c − φ̇_i) dt      (clamping anti-windup at the limit)

The wheel-speed command is :func:`nh_envs.dynamics.rigid.wheel_speeds` of ``ν_c``.

Baseline
    ``kinematic_pi``: the wheel-speed command tracked by one PI loop per wheel with clamping
    anti-windup at the torque limit (what a Pioneer's firmware does, Lang (2013)). Its PI gains
    are placed from the nominal wheel-space inertia ``J`` at a closed-loop bandwidth ``λ`` and
    damping ``ζ``: ``K_p = 2 ζ λ J``, ``K_i = λ² J`` (the double pole of ``J s² + K_p s + K_i``).
    ``λ = 10 rad/s`` (chosen): a fifth of the Nyquist rate at dt = 0.02 s (``K_p dt / J = 0.4``,
    far inside the explicit-Euler limit 2) and as fast as the kinematic loop ``k1 = 10 1/s``;
    ``ζ = 1``: no overshoot. :func:`wheel_pi_law` takes the geometry and the gains explicitly
    so an estimator-driven variant (:mod:`baselines.ekf_kanayama`) reuses it with ``r̂, b̂``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from nh_envs.dynamics.rigid import wheel_space_inertia, wheel_speeds
from nh_envs.params import RobotParams
from nh_envs.validation import real_fields

from .base import Baseline, register_baseline
from .kanayama import KanayamaGains, kinematic_errors, velocity_command
from .measurement import Measured, lib, read_measurement, torque_rows

__all__ = ["WheelPIGains", "pi_gains", "pi_step", "wheel_pi_law", "KinematicPI"]


@dataclass(frozen=True, slots=True)
class WheelPIGains(KanayamaGains):
    """Kanayama gains plus the wheel-speed PI loop (module docstring: the tuning rule)."""

    bandwidth: float = 10.0  # λ, closed-loop bandwidth of each wheel loop [rad/s] (chosen)
    damping: float = 1.0  # ζ (chosen: critically damped)
    kp: float | None = None  # K_p [N m s/rad]; None: 2 ζ λ J from the nominal robot
    ki: float | None = None  # K_i [N m/rad]; None: λ² J from the nominal robot

    def __post_init__(self) -> None:
        real_fields(self, positive_only=True, optional=False, skip=("kp", "ki"))
        real_fields(self, positive_only=True, skip=("k1", "k2", "k3", "bandwidth", "damping"))


def pi_gains(g: WheelPIGains, p: RobotParams) -> tuple[float, float]:
    """``(K_p, K_i)``: the explicit gains, or the pole-placement rule of the module docstring."""
    j = wheel_space_inertia(p)
    kp = 2.0 * g.damping * g.bandwidth * j if g.kp is None else float(g.kp)
    ki = g.bandwidth * g.bandwidth * j if g.ki is None else float(g.ki)
    return kp, ki


def pi_step(err: Any, integ: Any, kp: float, ki: float, dt: float, limit: Any) -> tuple[Any, Any]:
    """One step of ``τ = K_p e + K_i ∫ e dt`` with clamping anti-windup at ``±limit``.

    The integral advances by ``e dt`` unless the candidate torque is beyond the limit *and* the
    error pushes it further out (conditional integration). Returns the saturated torque and the
    new integral. Written with arithmetic masks only, so floats and arrays of any matching shape
    run the same lines.
    """
    cand = integ + err * dt
    tau_c = kp * err + ki * cand
    windup = (abs(tau_c) > limit) * (err * tau_c > 0)  # 1 where integrating would wind up
    new = cand - windup * (err * dt)
    tau = kp * err + ki * new
    tau = tau - (tau > limit) * (tau - limit) - (tau < -limit) * (tau + limit)  # saturate
    return tau, new


def wheel_pi_law(
    z: Measured,
    integral: np.ndarray,
    g: KanayamaGains,
    geometry: Any,
    kp: float,
    ki: float,
    dt: float,
    limit: Any,
) -> tuple[np.ndarray, np.ndarray]:
    """Kanayama's wheel-speed command tracked by :func:`pi_step` (module docstring).

    ``geometry`` is the robot the controller believes (it reads ``wheel_radius`` and
    ``half_track``: the nominal robot, or an estimator's ``r̂, b̂``); ``integral`` is ``(n, 2)``.
    Returns torques ``(n, 2)`` [N m] and the new integral.
    """
    e1, e2, e3 = kinematic_errors(z)
    vc, wc = velocity_command(e1, e2, e3, z.vr, z.wr, g, lib(z.x))
    om_rc, om_lc = wheel_speeds(vc, wc, geometry)
    i_r, i_l = (float(integral[0, 0]), float(integral[0, 1])) if integral.shape[0] == 1 else (
        integral[:, 0], integral[:, 1])  # fmt: skip
    tau_r, i_r = pi_step(om_rc - z.om_r, i_r, kp, ki, dt, limit)
    tau_l, i_l = pi_step(om_lc - z.om_l, i_l, kp, ki, dt, limit)
    return torque_rows(tau_r, tau_l), torque_rows(i_r, i_l)


@register_baseline("kinematic_pi")
class KinematicPI(Baseline):
    """Kanayama's wheel-speed command (Lang 2013) tracked by a PI loop per wheel with anti-windup.

    Uses the nominal ``r, b`` for the wheel-speed command and the nominal wheel-space inertia to
    place the PI gains (module docstring); no other model knowledge. Internal state: the two
    integrals ``∫ (φ̇_i,c − φ̇_i) dt`` per env.
    """

    tasks = ("tracking",)
    Gains = WheelPIGains

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.kp, self.ki = pi_gains(self.gains, self.nominal)

    def initial_state(self, n: int) -> dict[str, np.ndarray]:
        return {"integral": np.zeros((n, 2))}

    def act(self, obs: np.ndarray, st: dict[str, np.ndarray]) -> np.ndarray:
        z = read_measurement(self, obs)
        p = self.nominal
        tau, st["integral"] = wheel_pi_law(
            z, st["integral"], self.gains, p, self.kp, self.ki, self.dt, p.torque_limit
        )
        return tau
