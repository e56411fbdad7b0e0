"""Kanayama's kinematic tracking law and the two torque-level baselines built on it.

Sources
    R. Fierro and F. L. Lewis, "Control of a nonholonomic mobile robot: backstepping kinematics
    into dynamics", J. Robotic Systems 14(3), 1997 (seed 001), eqs. 19-23 and §5.3 controller 1;
    X. Lang, "A trajectory tracking controller design for a nonholonomic mobile robot", 2013
    (seed 002), "Kinematic Model and Controller Design" (wheel-speed form, linearisation).
    Y. Kanayama et al., "A stable tracking control method for an autonomous mobile robot",
    ICRA 1990 (the law itself). Restated in ``shared/spec/controllers.md`` §1.

Glossary
    ``q = (x, y, θ)``       measured pose of the axle midpoint [m, m, rad]
    ``ν = (v, ω)``          measured body velocities [m/s, rad/s]
    ``q_r, ν_r``            reference pose and velocities ``(v_r, ω_r)``; ``v̇_r, ω̇_r`` their rates
    ``e = (e1, e2, e3)``    robot-frame tracking error (001 eq. 19), from
                            :func:`nh_envs.tasks.tracking_errors`
    ``ν_c = (v_c, ω_c)``    velocity command (001 eq. 21); ``ν̇_c`` its time derivative (eq. 22)
    ``k1, k2, k3``          kinematic gains [1/s, 1/m², 1/m]
    ``r, b``                wheel radius and half track [m]; ``φ̇_i`` wheel spin rates [rad/s]
    ``M̄, C(ν), F(ν), B̄``    reduced dynamics of ``models.md`` (computed by
                            :func:`nh_envs.dynamics.rigid.inverse_dynamics`)
    ``K_p, K_i``            wheel-speed PI gains [N m s/rad, N m/rad]

Laws (pure functions on floats or ``(n,)`` arrays)::

    ė1 =  ω e2 − v + v_r cos e3,  ė2 = −ω e1 + v_r sin e3,  ė3 = ω_r − ω        (001 eq. 20)
    v_c = v_r cos e3 + k1 e1,     ω_c = ω_r + k2 v_r e2 + k3 v_r sin e3       (001 eq. 21)
    ν̇_c = [v̇_r cos e3, ω̇_r + k2 v̇_r e2 + k3 v̇_r sin e3]
          + [[k1, 0, −v_r sin e3], [0, k2 v_r, k3 v_r cos e3]] ė                (001 eq. 22)
    φ̇_R,c = (v_c + b ω_c)/r,     φ̇_L,c = (v_c − b ω_c)/r                      (002)

Baselines
    ``kinematic_pvt`` (001 §5.3 controller 1, "perfect velocity tracking"):
    ``τ = B̄⁻¹ [M̄ ν̇_c + C(ν) ν + F(ν)]`` with the nominal robot and no velocity feedback.
    ``kinematic_pi``: the wheel-speed command tracked by one PI loop per wheel
    ``τ_i = K_p (φ̇_i,c − φ̇_i) + K_i ∫ (φ̇_i,c − φ̇_i) dt`` with clamping anti-windup at the torque
    limit (what a Pioneer's firmware does, 002). Its PI gains are placed from the nominal
    wheel-space inertia (:func:`wheel_space_inertia`) at a closed-loop bandwidth ``λ`` and damping
    ``ζ``: ``K_p = 2 ζ λ J``, ``K_i = λ² J`` (the double pole of ``J s² + K_p s + K_i``).
    ``λ = 10 rad/s`` (chosen): a fifth of the Nyquist rate at dt = 0.02 s (``K_p dt / J = 0.4``,
    far inside the explicit-Euler limit 2) and as fast as the kinematic loop ``k1 = 10 1/s``;
    ``ζ = 1``: no overshoot. :func:`wheel_speed_command` and :func:`pi_step` take ``r, b`` and the
    gains explicitly so an estimator-driven variant (``ekf_kanayama``) reuses them with ``r̂, b̂``.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from types import ModuleType
from typing import Any, NamedTuple

import numpy as np

from nh_envs.dynamics.rigid import inverse_dynamics
from nh_envs.params import RobotParams
from nh_envs.tasks import tracking_errors

from .base import Baseline, register_baseline

__all__ = [
    "KanayamaGains",
    "check_positive_gains",
    "WheelPIGains",
    "Measured",
    "read_measurement",
    "lib",
    "error_rates",
    "velocity_command",
    "velocity_command_rate",
    "wheel_speed_command",
    "wheel_space_inertia",
    "pi_gains",
    "pi_step",
    "kinematic_errors",
    "wheel_pi_law",
    "torque_rows",
    "KinematicPVT",
    "KinematicPI",
]


def check_positive_gains(owner: Any) -> None:
    """Every float field of a gains dataclass must be finite and > 0 (``None`` allowed)."""
    for f in dataclasses.fields(owner):
        v = getattr(owner, f.name)
        if v is None or isinstance(v, (bool, str)):
            continue
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise ValueError(
                f"{type(owner).__name__}.{f.name} must be a finite number > 0, got {v!r}"
            )


@dataclass(frozen=True, slots=True)
class KanayamaGains:
    """Kinematic gains (001 §5.2: ``K = (10, 5, 4)``, chosen there for critical damping)."""

    k1: float = 10.0  # [1/s]
    k2: float = 5.0  # [1/m^2]
    k3: float = 4.0  # [1/m]

    def __post_init__(self) -> None:
        check_positive_gains(self)


@dataclass(frozen=True, slots=True)
class WheelPIGains:
    """Kanayama gains plus the wheel-speed PI loop (module docstring: the tuning rule)."""

    k1: float = 10.0  # [1/s]
    k2: float = 5.0  # [1/m^2]
    k3: float = 4.0  # [1/m]
    bandwidth: float = 10.0  # λ, closed-loop bandwidth of each wheel loop [rad/s] (chosen)
    damping: float = 1.0  # ζ (chosen: critically damped)
    kp: float | None = None  # K_p [N m s/rad]; None: 2 ζ λ J from the nominal robot
    ki: float | None = None  # K_i [N m/rad]; None: λ² J from the nominal robot

    def __post_init__(self) -> None:
        check_positive_gains(self)


# -- measurement decoding ---------------------------------------------------------------------
class Measured(NamedTuple):
    """The fields of the ``"measurement"`` observation the tracking laws read.

    Each field is a ``(n,)`` array, or a float when the batch has one row (the scalar fast path:
    the same formulas run with ``m = math``; :func:`lib` picks the library).
    """

    t: Any
    x: Any
    y: Any
    theta: Any
    v: Any
    w: Any
    om_r: Any
    om_l: Any
    xr: Any
    yr: Any
    thr: Any
    vr: Any
    wr: Any
    dvr: Any
    dwr: Any


_FIELDS = (
    "time", "x", "y", "theta", "v", "omega", "wheel_speed_R", "wheel_speed_L",
    "ref_x", "ref_y", "ref_theta", "ref_v", "ref_omega", "ref_dv", "ref_domega",
)  # fmt: skip


def read_measurement(b: Baseline, obs: np.ndarray) -> Measured:
    """Decode a batched measurement observation ``(n, d)`` into :class:`Measured`.

    One row gives floats (scalar fast path), several rows ``(n,)`` arrays.
    """
    idx = b.__dict__.get("_measured_idx")
    if idx is None:
        for name in _FIELDS:
            b.col(obs[:1], name)  # a clear KeyError for a field the env does not publish
        idx = np.array([b._index[name] for name in _FIELDS])
        b.__dict__["_measured_idx"] = idx
    if obs.shape[0] == 1:
        return Measured(*obs[0, idx].tolist())
    return Measured(*obs[:, idx].T)


def lib(a: Any) -> ModuleType:
    """``math`` for floats (the scalar fast path), ``numpy`` for arrays."""
    return math if isinstance(a, float) else np


# -- the kinematic law ------------------------------------------------------------------------
def error_rates(
    e1: Any, e2: Any, e3: Any, v: Any, w: Any, vr: Any, wr: Any, m: ModuleType = np
) -> tuple[Any, Any, Any]:
    """ė = (ω e2 − v + v_r cos e3, −ω e1 + v_r sin e3, ω_r − ω)  (001 eq. 20)."""
    return w * e2 - v + vr * m.cos(e3), -w * e1 + vr * m.sin(e3), wr - w


def velocity_command(
    e1: Any, e2: Any, e3: Any, vr: Any, wr: Any, g: KanayamaGains | Any, m: ModuleType = np
) -> tuple[Any, Any]:
    """ν_c = (v_r cos e3 + k1 e1, ω_r + k2 v_r e2 + k3 v_r sin e3)  (001 eq. 21)."""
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
    g: KanayamaGains | Any,
    m: ModuleType = np,
) -> tuple[Any, Any]:
    """ν̇_c in closed form (001 eq. 22), ``ė`` from eq. 20 with the measured ``ν``::

    v̇_c = v̇_r cos e3 + k1 ė1 − v_r sin e3 ė3
    ω̇_c = ω̇_r + k2 v̇_r e2 + k3 v̇_r sin e3 + k2 v_r ė2 + k3 v_r cos e3 ė3
    """
    de1, de2, de3 = error_rates(e1, e2, e3, v, w, vr, wr, m)
    s3, c3 = m.sin(e3), m.cos(e3)
    dvc = dvr * c3 + g.k1 * de1 - vr * s3 * de3
    dwc = dwr + g.k2 * dvr * e2 + g.k3 * dvr * s3 + g.k2 * vr * de2 + g.k3 * vr * c3 * de3
    return dvc, dwc


def wheel_speed_command(vc: Any, wc: Any, r: Any, b: Any) -> tuple[Any, Any]:
    """φ̇_R,c = (v_c + b ω_c)/r, φ̇_L,c = (v_c − b ω_c)/r [rad/s]  (002, wheel-speed form).

    ``r, b`` are explicit so an estimator can pass its current ``r̂, b̂``.
    """
    return (vc + b * wc) / r, (vc - b * wc) / r


# -- the wheel-speed PI loop ------------------------------------------------------------------
def wheel_space_inertia(p: RobotParams) -> float:
    """Diagonal of the wheel-space inertia ``J = B̄⁻¹ M̄ B̄⁻ᵀ`` [kg m²] (*derived*).

    With ``Ω = B̄ᵀ ν`` (no-slip rolling, ``B̄ᵀ = (1/r)[[1, b], [1, −b]]``) the reduced dynamics
    ``M̄ ν̇ = B̄ τ`` read ``J Ω̇ = τ``; its diagonal is ``(r²/4)(M̄₁₁ + M̄₂₂/b²)`` (the
    off-diagonal ``(r²/4)(M̄₁₁ − M̄₂₂/b²)`` couples the wheels and is ignored by per-wheel PI).
    """
    r, b = p.wheel_radius, p.half_track
    return 0.25 * r * r * (p.mass_eff + p.inertia_eff / (b * b))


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


# -- baselines --------------------------------------------------------------------------------
def torque_rows(tau_r: Any, tau_l: Any) -> np.ndarray:
    """Torques ``(n, 2)`` from per-wheel floats (one row) or ``(n,)`` arrays."""
    return np.array([tau_r, tau_l], dtype=float).T.reshape(-1, 2)


def kinematic_errors(z: Measured) -> tuple[Any, Any, Any]:
    """``(e1, e2, e3)`` of the measurement (001 eq. 19, via :func:`nh_envs.tasks.tracking_errors`)."""
    return tracking_errors(z.x, z.y, z.theta, z.xr, z.yr, z.thr, lib(z.x))


def wheel_pi_law(
    z: Measured,
    integral: np.ndarray,
    g: WheelPIGains | KanayamaGains | Any,
    r: Any,
    b: Any,
    kp: float,
    ki: float,
    dt: float,
    limit: Any,
) -> tuple[np.ndarray, np.ndarray]:
    """Kanayama's wheel-speed command (001 eq. 21, 002) tracked by :func:`pi_step`.

    ``r, b`` are the geometry the controller believes (nominal, or an estimator's ``r̂, b̂``);
    ``integral`` is ``(n, 2)``. Returns torques ``(n, 2)`` [N m] and the new integral.
    """
    e1, e2, e3 = kinematic_errors(z)
    vc, wc = velocity_command(e1, e2, e3, z.vr, z.wr, g, lib(z.x))
    om_rc, om_lc = wheel_speed_command(vc, wc, r, b)
    i_r, i_l = (float(integral[0, 0]), float(integral[0, 1])) if integral.shape[0] == 1 else (
        integral[:, 0], integral[:, 1])  # fmt: skip
    tau_r, i_r = pi_step(om_rc - z.om_r, i_r, kp, ki, dt, limit)
    tau_l, i_l = pi_step(om_lc - z.om_l, i_l, kp, ki, dt, limit)
    return torque_rows(tau_r, tau_l), torque_rows(i_r, i_l)


@register_baseline("kinematic_pvt")
class KinematicPVT(Baseline):
    """001 §5.3 controller 1: ``τ = B̄⁻¹ [M̄ ν̇_c + C(ν) ν + F(ν)]``, no velocity feedback.

    The acceleration command is the closed-form derivative of Kanayama's velocity command
    (001 eq. 22) with the nominal model; the velocity error ``ν_c − ν`` is never fed back, so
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
        tau_r, tau_l = inverse_dynamics(z.v, z.w, dvc, dwc, self.nominal, 0.0, 0.0, m)
        return torque_rows(tau_r, tau_l)


@register_baseline("kinematic_pi")
class KinematicPI(Baseline):
    """Kanayama's wheel-speed command (002) tracked by a PI loop per wheel with anti-windup.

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
            z,
            st["integral"],
            self.gains,
            p.wheel_radius,
            p.half_track,
            self.kp,
            self.ki,
            self.dt,
            p.torque_limit,
        )
        return tau
