"""Rigid plant: reduced nonholonomic dynamics with the no-slip constraints (ε = 0).

State
    ``s = (x, y, θ, φR, φL, v, ω)``: pose of the axle midpoint P0 [m, m, rad], wheel angles
    [rad], forward speed of P0 [m/s] and yaw rate [rad/s]. Batched arrays have shape (N, 7).
Input
    ``τ = (τR, τL)`` wheel torques [N m], saturated at ``±torque_limit``; ``τ_d = (d_v, d_ω)``
    a bounded generalised disturbance [N, N m] (the τ_d of Fierro & Lewis (1997), eq. (11)),
    held over the step.
Parameters
    :class:`nh_envs.params.RobotParams` (scalar) or ``BatchedRobotParams`` (one row per robot).

Equations (docs/models.md, "Rigid model": Fierro & Lewis (1997), eqs. (6) and (9)-(11)
rewritten at P0, and Dhaouadi & Hatab (2013))::

    ẋ = v cos θ,  ẏ = v sin θ,  θ̇ = ω          (Fierro & Lewis (1997), eq. (6), a = 0 at P0)
    ΩR = (v + bω)/r,  ΩL = (v − bω)/r                              (no-slip rolling)
    M̄ ν̇ + C(ν) ν + F(ν) = B̄ τ + τ_d                  (Fierro & Lewis (1997), eq. (11))
    M̄ = diag(m + 2 I_w/r²,  I_G + m a² + 2 b² I_w/r²)
    C(ν) = [[0, −m a ω], [m a ω, 0]],   B̄ = (1/r) [[1, 1], [b, −b]]
    F(ν) = B̄ τ_f(Ω),  τ_f,i = c_v Ω_i + c_c tanh(Ω_i/Ω_s)          (per-wheel shaft friction)

Every function is written on *components* (floats or ``(N,)`` arrays) with the math library
``m`` passed in (``math`` or ``numpy``), so the single env's scalar fast path and the batched
vector env run the same formulas.
"""

from __future__ import annotations

from collections.abc import Sequence
from types import ModuleType
from typing import Any

import numpy as np

from ..params import Robot, ShaftFrictionParams
from .inputs import Inputs, WheelPair, state_tuple
from .integrators import rk4_substeps

__all__ = [
    "STATE_DIM",
    "RigidState",
    "wheel_speeds",
    "body_velocity",
    "shaft_friction",
    "shaft_friction_slope",
    "saturate",
    "saturate_scalar",
    "generalized_force",
    "accelerations",
    "derivatives",
    "inverse_dynamics",
    "kinetic_energy",
    "rhs",
    "advance",
    "step",
    "step_components",
    "initial_state",
    "wheel_torques",
    "wheel_space_inertia",
]

STATE_DIM = 7
X, Y, TH, PHR, PHL, V, W = range(7)


#: the state by name: ``RigidState(x, y, theta, phi_r, phi_l, v, omega)``
RigidState = state_tuple(
    "RigidState",
    ("v", "omega"),
    __name__,
    "The rigid plant's state by name: the shared pose and wheel angles, the forward speed "
    "``v`` of P0 [m/s] and the yaw rate ``omega`` [rad/s] (module docstring).",
)


def wheel_speeds(v: Any, w: Any, p: Robot) -> tuple[Any, Any]:
    """ΩR = (v + bω)/r, ΩL = (v − bω)/r  [rad/s]: no-slip rolling (docs/models.md, "Rigid
    model")."""
    bw, r = p.half_track * w, p.wheel_radius
    return (v + bw) / r, (v - bw) / r


def body_velocity(om_r: Any, om_l: Any, p: Robot) -> tuple[Any, Any]:
    """Inverse of :func:`wheel_speeds`: v = r (ΩR + ΩL)/2, ω = r (ΩR − ΩL)/(2b)."""
    return (
        0.5 * p.wheel_radius * (om_r + om_l),
        0.5 * p.wheel_radius * (om_r - om_l) / p.half_track,
    )


def shaft_friction(om: Any, p: ShaftFrictionParams, m: ModuleType = np) -> Any:
    """τ_f,i = c_v Ω_i + c_c tanh(Ω_i / Ω_s) [N m]: the per-wheel shaft friction
    (docs/models.md, "Rigid model").

    A scalar coefficient that is exactly zero skips its term (the same value, fewer array ops).
    """
    cv, cc = p.viscous_friction, p.coulomb_friction
    if type(cc) is float and cc == 0.0:
        return 0.0 if (type(cv) is float and cv == 0.0) else cv * om
    return cv * om + cc * m.tanh(om / p.coulomb_speed)


def shaft_friction_slope(om: Any, p: ShaftFrictionParams, m: ModuleType = np) -> Any:
    """∂τ_f,i/∂Ω_i = c_v + c_c (1 − tanh²(Ω_i/Ω_s)) / Ω_s [N m s] (≥ 0): the slope of
    :func:`shaft_friction`, for a linearly implicit friction term. A scalar ``c_c`` that is
    exactly zero skips the Coulomb term."""
    cv, cc = p.viscous_friction, p.coulomb_friction
    if type(cc) is float and cc == 0.0:
        return cv
    th = m.tanh(om / p.coulomb_speed)
    return cv + cc * (1.0 - th * th) / p.coulomb_speed


def saturate(tau: Any, p: Robot) -> Any:
    """Clip each wheel torque to ``±torque_limit`` (arrays; broadcast over rows).

    ``np.clip``'s own definition, ``minimum(maximum(τ, −lim), lim)``, without its Python-level
    wrapper (the same numbers; a float64 limit, as ``np.clip`` would promote to)."""
    lim = p.torque_limit
    if type(lim) is float:
        return np.minimum(np.maximum(tau, np.float64(-lim)), np.float64(lim))
    lim = np.asarray(lim, dtype=float)
    if lim.ndim == 1:
        lim = lim[:, None]
    return np.minimum(np.maximum(tau, -lim), lim)


def saturate_scalar(torque: tuple[float, float], p: Robot) -> WheelPair:
    """:func:`saturate` for one robot's ``(τR, τL)`` floats (the single env's fast path)."""
    lim = p.torque_limit
    return WheelPair(min(max(torque[0], -lim), lim), min(max(torque[1], -lim), lim))


def generalized_force(
    inputs: Inputs, om_r: Any, om_l: Any, p: Robot, m: ModuleType = np
) -> tuple[Any, Any]:
    """Q = B̄ (τ − τ_f(Ω)) + τ_d: (force along the heading [N], yaw moment [N m]), with the
    inputs ``inputs = (τR, τL, d_v, d_ω)`` and the wheel speeds ``Ω``."""
    tau_r, tau_l, d_v, d_w = inputs
    net_r = tau_r - shaft_friction(om_r, p, m)
    net_l = tau_l - shaft_friction(om_l, p, m)
    return (net_r + net_l) / p.wheel_radius + d_v, p.half_track * (
        net_r - net_l
    ) / p.wheel_radius + d_w


def accelerations(v: Any, w: Any, inputs: Inputs, p: Robot, m: ModuleType = np) -> tuple[Any, Any]:
    """ν̇ = M̄⁻¹ (B̄ τ + τ_d − C(ν) ν − F(ν)) (Fierro & Lewis (1997), eq. (11), written
    out in docs/models.md "Rigid model")::

    (m + 2I_w/r²) v̇ − m a ω² = (τR + τL − τ_f,R − τ_f,L)/r + d_v
    (I_G + m a² + 2b²I_w/r²) ω̇ + m a v ω = b(τR − τL − τ_f,R + τ_f,L)/r + d_ω
    """
    om_r, om_l = wheel_speeds(v, w, p)
    return _accelerations(v, w, om_r, om_l, inputs, p, m)


def _accelerations(
    v: Any, w: Any, om_r: Any, om_l: Any, inputs: Inputs, p: Robot, m: ModuleType
) -> tuple[Any, Any]:
    """:func:`accelerations` with the wheel speeds already known (the hot path)."""
    q_v, q_w = generalized_force(inputs, om_r, om_l, p, m)
    ma = p.mass * p.com_offset
    return (q_v + ma * w * w) / p.mass_eff, (q_w - ma * v * w) / p.inertia_eff


def derivatives(
    s: Sequence[Any] | np.ndarray, inputs: Inputs, p: Robot, m: ModuleType = np
) -> tuple[Any, ...]:
    """ṡ for the state components ``s = (x, y, θ, φR, φL, v, ω)`` and the ``inputs``."""
    x, y, th, phr, phl, v, w = s
    om_r, om_l = wheel_speeds(v, w, p)
    vd, wd = _accelerations(v, w, om_r, om_l, inputs, p, m)
    return (v * m.cos(th), v * m.sin(th), w, om_r, om_l, vd, wd)


def inverse_dynamics(
    v: Any,
    w: Any,
    vd: Any,
    wd: Any,
    p: Robot,
    *,
    d_v: Any = 0.0,
    d_w: Any = 0.0,
    m: ModuleType = np,
) -> tuple[Any, Any]:
    """τ = B̄⁻¹ [M̄ ν̇ + C(ν) ν + F(ν) − τ_d]: the torques that give the accelerations ν̇.

    ``B̄⁻¹ = (r/2) [[1, 1/b], [1, −1/b]]``. Used by the computed-torque controllers and by the
    references' feasibility check (one formula, one place).
    """
    om_r, om_l = wheel_speeds(v, w, p)
    ma = p.mass * p.com_offset
    f_v = p.mass_eff * vd - ma * w * w - d_v  # required (B̄ τ_net)_v
    f_w = p.inertia_eff * wd + ma * v * w - d_w  # required (B̄ τ_net)_ω
    net_r, net_l = wheel_torques(f_v, f_w, p)
    return net_r + shaft_friction(om_r, p, m), net_l + shaft_friction(om_l, p, m)


def kinetic_energy(v: Any, w: Any, p: Robot) -> Any:
    """½ νᵀ M̄ ν [J] (conserved with τ = 0 and no friction, since C is skew)."""
    return 0.5 * (p.mass_eff * v * v + p.inertia_eff * w * w)


def rhs(state: np.ndarray, torque: np.ndarray, disturbance: np.ndarray, p: Robot) -> np.ndarray:
    """Batched ``ṡ = f(s, τ, τ_d)`` on arrays ``(N, 7), (N, 2), (N, 2) -> (N, 7)``."""
    inputs = Inputs(torque[:, 0], torque[:, 1], disturbance[:, 0], disturbance[:, 1])
    return np.stack(derivatives(state.T, inputs, p, np), axis=-1)


def step_components(
    s: Sequence[Any], inputs: Inputs, p: Robot, dt: float, n_sub: int, m: ModuleType = np
) -> tuple[Any, ...]:
    """Advance the components ``s`` by ``dt`` with the ``inputs`` held (RK4, ``n_sub``
    substeps); the new state by name, a :data:`RigidState`.

    Torques must already be saturated.
    """
    return RigidState._make(rk4_substeps(derivatives, s, dt, n_sub, inputs, p, m))


def advance(
    state: np.ndarray,
    tau: np.ndarray,
    p: Robot,
    dt: float,
    n_sub: int,
    disturbance: np.ndarray | None = None,
) -> np.ndarray:
    """Batched rigid step ``(N, 7) -> (N, 7)``, torques ``tau`` already saturated: RK4.

    The integrator sees the state as one component, the ``(7, N)`` array whose rows are
    the state's components (:func:`_stacked_derivatives`): RK4's element-wise updates then run
    once on the whole array instead of once per component (the same operations on every
    element, so the same numbers, in a fraction of the numpy calls).
    """
    d = np.zeros_like(tau) if disturbance is None else np.asarray(disturbance, dtype=float)
    inputs = Inputs(tau[:, 0], tau[:, 1], d[:, 0], d[:, 1])
    (out,) = rk4_substeps(_stacked_derivatives, (state.T,), dt, n_sub, inputs, p, np)
    return out.T


def _stacked_derivatives(
    s: Sequence[np.ndarray], inputs: Inputs, p: Robot, m: ModuleType
) -> tuple[np.ndarray]:
    """:func:`derivatives` of the 1-tuple ``s`` of the ``(7, N)`` state (one row per
    component) as a 1-tuple of the ``(7, N)`` derivative: the integrator's single component."""
    return (np.array(derivatives(s[0], inputs, p, m)),)


def step(
    state: np.ndarray,
    torque: np.ndarray,
    p: Robot,
    dt: float,
    n_sub: int = 2,
    disturbance: np.ndarray | None = None,
) -> np.ndarray:
    """Batched rigid step ``(N, 7) -> (N, 7)``: saturate τ, then RK4 over ``dt``."""
    state = np.asarray(state, dtype=float)
    tau = saturate(np.asarray(torque, dtype=float), p)
    return advance(state, tau, p, dt, n_sub, disturbance)


def initial_state(pose: np.ndarray, velocity: np.ndarray) -> np.ndarray:
    """State rows ``(x, y, θ, 0, 0, v, ω)`` from poses ``(N, 3)`` and velocities ``(N, 2)``."""
    pose = np.atleast_2d(np.asarray(pose, dtype=float))
    vel = np.atleast_2d(np.asarray(velocity, dtype=float))
    n = pose.shape[0]
    return np.concatenate([pose, np.zeros((n, 2)), vel], axis=1)


# -- used by the controllers ------------------------------------------------------------------
def wheel_torques(q_v: Any, q_w: Any, p: Robot) -> tuple[Any, Any]:
    """τ = B̄⁻¹ Q: the wheel torques [N m] that produce the generalised force ``Q = (q_v, q_ω)``
    [N, N m], with ``B̄⁻¹ = (r/2) [[1, 1/b], [1, −1/b]]`` (Fierro & Lewis (1997), eq. (12)).

    ``p`` needs only ``wheel_radius`` and ``half_track`` (floats or ``(N,)`` arrays).
    """
    half_r = 0.5 * p.wheel_radius
    return half_r * (q_v + q_w / p.half_track), half_r * (q_v - q_w / p.half_track)


def wheel_space_inertia(p: Robot) -> Any:
    """Diagonal of the wheel-space inertia ``J = B̄⁻¹ M̄ B̄⁻ᵀ`` [kg m²].

    With ``Ω = B̄ᵀ ν`` (no-slip rolling, ``B̄ᵀ = (1/r) [[1, b], [1, −b]]``) the reduced dynamics
    ``M̄ ν̇ = B̄ τ`` read ``J Ω̇ = τ``; its diagonal is ``(r²/4)(M̄₁₁ + M̄₂₂/b²)`` (the
    off-diagonal ``(r²/4)(M̄₁₁ − M̄₂₂/b²)`` couples the wheels).
    """
    r, b = p.wheel_radius, p.half_track
    return 0.25 * r * r * (p.mass_eff + p.inertia_eff / (b * b))
