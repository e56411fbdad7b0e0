"""The flexible (ε-slip) model: singularly perturbed wheel slip, the rigid model at ε = 0.

State
    ``s = (x, y, θ, φR, φL, u, w, ω, ΩR, ΩL)`` (:data:`STATE_DIM` = 10): pose of the axle
    midpoint P0 [m, m, rad] and wheel angles [rad] (the five components shared with every
    plant), then the body velocities ``ν5``: forward ``u`` and lateral ``w`` velocity of P0
    [m/s], yaw rate ``ω`` [rad/s] and wheel spin rates ``ΩR, ΩL`` [rad/s]. Batched: (N, 10).
Input
    ``τ = (τR, τL)`` wheel torques [N m], saturated at ``±torque_limit`` (``rigid.saturate``);
    ``τ_d = (d_v, d_ω)`` the generalised disturbance [N, N m] of the rigid plant, acting on the
    ``u`` and ``ω`` equations; both held over the step (zero-order hold).
Parameters
    :class:`nh_envs.params.RobotParams` or ``BatchedRobotParams`` (the robot) and
    :class:`FlexibleParams` ``(epsilon, grip, delta, g)`` (the contact). Stiffnesses are
    ``D = D0/ε``, ``G = G0/ε`` with the normalised ``D0 = G0 = 1 N`` (LAJD (2021), §2).

Model (docs/models.md, "Flexible model": the structure of LAJD (2021), §2 and §3.2, whose
equations are not given there; the formulas are *derived*)::

    ẋ = u cos θ − w sin θ,  ẏ = u sin θ + w cos θ,  θ̇ = ω,  φ̇i = Ωi   (kinematics with slip)
    σ = (w, sR, sL) = H ν5,  sR = u + bω − rΩR,  sL = u − bω − rΩL          (slip velocities)
    V_R,L = sqrt((u ± bω)² + w² + δ²)          (wheel-centre speed: LAJD (2021), §2, "V + δ")
    F^x_i = −G s_i / V_i,   F^y_i = −D w / V_i                 (creep forces, LAJD (2021), §2)
    m (u̇ − ω w − a ω²)    = F^x_R + F^x_L + d_v                            (Newton-Euler)
    m (ẇ + a ω̇ + ω u)     = F^y_R + F^y_L
    I_0 ω̇ + m a (ẇ + ω u) = b (F^x_R − F^x_L) + d_ω,   I_0 = I_G + m a²
    I_w Ω̇_i              = τ_i − τ_f,i(Ω_i) − r F^x_i                     (wheel spin)

In matrix form ``M ν̇5 = f(ν5, τ) + Hᵀ λ`` with ``λ = (F^y_R + F^y_L, F^x_R, F^x_L)`` the
contact forces, ``M = diag(m, [[m, m a], [m a, I_0]], I_w, I_w)`` and ``f`` the torques, shaft
friction, disturbance and gyroscopic terms (which do no work). The creep law is
``H ν5 = −ε C λ`` with the compliance ``C = diag(1/(D0 Σ 1/V_i), V_R/G0, V_L/G0)``; at ε = 0
it is the no-slip constraint ``H ν5 = 0`` and ``λ`` its Lagrange multiplier: the rigid model
(:mod:`nh_envs.dynamics.rigid`). The step that integrates it is :mod:`.imex`.

*Massless wheels* (``I_w = 0``: ``fierro_lewis``, ``dong_xu``): the spin equation is
algebraic, ``F^x_i = (τ_i − τ_f,i)/r``, and ``Ω_i`` is *eliminated*: it follows from the creep
law, ``r Ω_i = u ± bω + ε V_i F^x_i / G0`` (solved in closed form without Coulomb friction,
by three bracketed Newton steps with it). Nothing is ever divided by ``I_w``; the state keeps
``Ω_i`` as an output.

*Grip* (``grip = µ_f``, off by default): each wheel's creep force is saturated smoothly on the
friction circle, ``F_i = S_i F_i,lin`` with ``S_i = (1 + (|F_i,lin| / F_max)⁴)^(−1/4)`` and
``F_max = µ_f N_i``, ``N_i = m g / 2`` the static load of one drive wheel (*chosen*: the centre
of mass offset and the castor's share are ignored). ``|F_i| < µ_f N_i`` always, and below half
the limit the force is within 1.6 % of the linear law. With massless wheels the longitudinal
force is imposed by the shaft, so the circle limits the lateral force (with the longitudinal
force counted in ``|F_lin|``). Grip needs ε > 0 (at ε = 0 there is no slip to saturate), and
with it on ε → 0 no longer gives the rigid model (the robot skids).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from types import ModuleType
from typing import Any

import numpy as np

from ...params import Robot
from ...validation import real
from .. import rigid
from ..inputs import Inputs, state_tuple

__all__ = [
    "FlexibleState",
    "STATE_DIM",
    "X",
    "Y",
    "TH",
    "PHR",
    "PHL",
    "U",
    "WLAT",
    "OM",
    "OMR",
    "OML",
    "D0",
    "G0",
    "FlexibleParams",
    "EPSILON_RANGE",
    "GRIP_RANGE",
    "any_nonzero",
    "massless_indicator",
    "wheel_centre_speeds",
    "slip_velocities",
    "grip_factors",
    "contact_forces",
    "massless_wheel_speeds",
    "derivatives",
    "rhs",
    "kinetic_energy",
    "power_balance",
    "contact_dissipation",
    "slow_manifold_slip",
    "frenet_rates",
    "initial_state",
]

STATE_DIM = 10
X, Y, TH, PHR, PHL, U, WLAT, OM, OMR, OML = range(10)


#: the state by name: ``FlexibleState(x, y, theta, phi_r, phi_l, u, w, omega, spin_r, spin_l)``
FlexibleState = state_tuple(
    "FlexibleState",
    ("u", "w", "omega", "spin_r", "spin_l"),
    __name__,
    "The flexible plant's state by name: the shared pose and wheel angles, the forward and "
    "lateral velocity ``u, w`` of P0 [m/s], the yaw rate ``omega`` [rad/s] and the wheel spin "
    "rates ``spin_r, spin_l`` (ΩR, ΩL) [rad/s] (module docstring).",
)


#: normalised stiffness coefficients (LAJD (2021), §2): D = D0/ε, G = G0/ε [N]
D0 = 1.0
G0 = 1.0


#: the range of a non-zero ε (``FlexibleParams.epsilon``: 0, or within it) [-]
EPSILON_RANGE = (1e-8, 1.0)
#: the range of the grip coefficient µ_f (``FlexibleParams.grip``) [-]
GRIP_RANGE = (1e-3, 10.0)


@dataclass(frozen=True, slots=True)
class FlexibleParams:
    """Contact parameters of the flexible plant (validated; the ranges keep every division and
    square of the step finite: no ``ZeroDivisionError`` or ``OverflowError`` at any accepted
    value).

    δ = 0.01 m/s is *chosen*: it reproduces the standstill relaxation time of docs/models.md
    (≈ 70 ns at ε = 3e-5 on the P3-DX) while changing the creep force by < 0.01 % above
    0.1 m/s.
    """

    epsilon: float = (
        3e-5  # ε = 1/G = 1/D with D0 = G0 = 1 N (LAJD (2021), §2): 0 or in [1e-8, 1] [-]
    )
    grip: float | None = (
        None  # µ_f, the friction circle's coefficient, in [1e-3, 10]; None: off [-]
    )
    delta: float = 0.01  # δ, regularisation of the wheel-centre speed, in [1e-6, 1] [m/s]
    g: float = 9.81  # gravity, for the normal loads N_i = m g / 2, in [0.01, 1000] [m/s²]

    def __post_init__(self) -> None:
        eps = real("FlexibleParams.epsilon", self.epsilon)
        if eps != 0.0 and not EPSILON_RANGE[0] <= eps <= EPSILON_RANGE[1]:
            raise ValueError(
                f"FlexibleParams.epsilon (epsilon) must be 0 (the rigid limit) or in "
                f"[{EPSILON_RANGE[0]:g}, {EPSILON_RANGE[1]:g}], got {self.epsilon!r}"
            )
        s = object.__setattr__
        s(self, "epsilon", eps)
        s(self, "delta", real("FlexibleParams.delta", self.delta, lo=1e-6, hi=1.0, unit="m/s"))
        s(self, "g", real("FlexibleParams.g", self.g, lo=0.01, hi=1000.0, unit="m/s²"))
        if self.grip is not None:
            lo, hi = GRIP_RANGE
            s(self, "grip", real("FlexibleParams.grip (grip)", self.grip, lo=lo, hi=hi))
            if self.epsilon == 0:
                raise ValueError(
                    "FlexibleParams.grip needs epsilon > 0 (the rigid limit has no slip to "
                    f"saturate), got grip={self.grip!r} with epsilon=0"
                )


# -- helpers on components ----------------------------------------------------------------
def any_nonzero(x: Any) -> bool:
    """Whether a float or an array has a non-zero entry (picks the branches of the step)."""
    if type(x) is float:
        return x != 0.0
    return bool(np.any(x))


def _clip(x: Any, lo: Any, hi: Any, m: ModuleType) -> Any:
    if m is math:
        return min(max(x, lo), hi)
    return np.minimum(np.maximum(x, lo), hi)


def massless_indicator(p: Robot) -> Any:
    """χ = 1 where I_w = 0 (massless wheels), else 0 (float or (N,) array)."""
    return (p.wheel_inertia == 0) * 1.0


def wheel_centre_speeds(
    u: Any, w: Any, om: Any, p: Robot, delta: float, m: ModuleType = np
) -> tuple[Any, Any]:
    """``V_R,L = sqrt((u ± bω)² + w² + δ²)`` [m/s]: LAJD (2021), §2's "V + δ", smoothed
    (docs/models.md, "Flexible model")."""
    vr = u + p.half_track * om
    vl = u - p.half_track * om
    base = w * w + delta * delta
    return m.sqrt(vr * vr + base), m.sqrt(vl * vl + base)


def slip_velocities(
    u: Any, w: Any, om: Any, om_r: Any, om_l: Any, p: Robot
) -> tuple[Any, Any, Any]:
    """``σ = H ν5 = (w, sR, sL)`` [m/s]: lateral slip and longitudinal slips
    (docs/models.md, "Flexible model").

    ``sR = u + bω − r ΩR``, ``sL = u − bω − r ΩL``. Floats or ``(N,)`` arrays.
    """
    b, r = p.half_track, p.wheel_radius
    return w, u + b * om - r * om_r, u - b * om - r * om_l


def grip_factors(
    sigma: Sequence[Any],
    centre: Sequence[Any],
    p: Robot,
    fp: FlexibleParams,
    m: ModuleType = np,
) -> tuple[Any, Any]:
    """Friction-circle factors ``S_i = (1 + (|F_i,lin| / µ_f N_i)⁴)^(−1/4)`` (1 with grip off),
    from the slip ``sigma = (w, sR, sL)`` (:func:`slip_velocities`) and the wheel-centre
    speeds ``centre = (V_R, V_L)`` (:func:`wheel_centre_speeds`).

    ``|F_i,lin|² = (G0² s_i² + D0² w²) / (ε V_i)²`` and ``N_i = m g / 2`` (module docstring).
    """
    if fp.grip is None:
        return 1.0, 1.0
    w, s_r, s_l = sigma
    v_r, v_l = centre
    fmax = fp.grip * p.mass * fp.g * 0.5
    k = 1.0 / (fp.epsilon * fmax) ** 2
    w2 = (D0 * w) ** 2
    q_r = k * ((G0 * s_r) ** 2 + w2) / (v_r * v_r)
    q_l = k * ((G0 * s_l) ** 2 + w2) / (v_l * v_l)
    return 1.0 / m.sqrt(m.sqrt(1.0 + q_r * q_r)), 1.0 / m.sqrt(m.sqrt(1.0 + q_l * q_l))


def massless_wheel_speeds(
    u: Any,
    om: Any,
    centre: Sequence[Any],
    inputs: Inputs,
    p: Robot,
    fp: FlexibleParams,
    m: ModuleType = np,
) -> tuple[Any, Any]:
    """Spin rates of massless wheels (I_w = 0), eliminated from the creep law (docs/models.md),
    at the body velocities ``u, ω``, the wheel-centre speeds ``centre = (V_R, V_L)`` and the
    torques of ``inputs``.

    ``F^x_i = (τ_i − τ_f,i(Ω_i))/r`` and ``r Ω_i = u ± bω + k_i (τ_i − τ_f,i(Ω_i))`` with
    ``k_i = ε V_i / (G0 r)``. Exact in closed form for viscous friction; with Coulomb friction
    three Newton steps, kept in the bracket ``Ω_lin ± k c_c/(r + k c_v)`` (the equation is
    strictly increasing in Ω, so its root is unique and inside it).
    """
    r, b = p.wheel_radius, p.half_track
    cv, cc, osp = p.viscous_friction, p.coulomb_friction, p.coulomb_speed
    v_r, v_l = centre
    tau_r, tau_l = inputs[0], inputs[1]
    out = []
    for roll, vi, tau in ((u + b * om, v_r, tau_r), (u - b * om, v_l, tau_l)):
        k = fp.epsilon * vi / (G0 * r)
        slope = r + k * cv
        om_lin = (roll + k * tau) / slope
        if any_nonzero(cc):
            half = k * cc / slope
            lo, hi = om_lin - half, om_lin + half
            om_i = om_lin
            for _ in range(3):
                th_ = m.tanh(om_i / osp)
                g = slope * om_i + k * cc * th_ - roll - k * tau
                dg = slope + k * cc * (1.0 - th_ * th_) / osp
                om_i = _clip(om_i - g / dg, lo, hi, m)
            out.append(om_i)
        else:
            out.append(om_lin)
    return out[0], out[1]


def contact_forces(
    nu: Sequence[Any], p: Robot, fp: FlexibleParams, m: ModuleType = np
) -> tuple[Any, Any, Any, Any]:
    """Creep forces ``(F^x_R, F^y_R, F^x_L, F^y_L)`` [N] in body axes at the body velocities
    ``nu = ν5 = (u, w, ω, ΩR, ΩL)`` (LAJD (2021), §2; docs/models.md, "Flexible model").

    ``F^x_i = −S_i (G0/ε) s_i / V_i``, ``F^y_i = −S_i (D0/ε) w / V_i`` (``S_i`` =
    :func:`grip_factors`). Needs ε > 0 (at ε = 0 they are constraint forces: see
    :func:`slow_manifold_slip`). With ``I_w = 0`` the state's ``Ω`` is ignored: the wheel
    speeds are eliminated (:func:`massless_wheel_speeds` needs the torques, so this function
    assumes they are already consistent, as in any state the plant returns).
    """
    u, w, om, om_r, om_l = nu
    centre = v_r, v_l = wheel_centre_speeds(u, w, om, p, fp.delta, m)
    sigma = _, s_r, s_l = slip_velocities(u, w, om, om_r, om_l, p)
    g_r, g_l = grip_factors(sigma, centre, p, fp, m)
    k_r = g_r / (fp.epsilon * v_r)
    k_l = g_l / (fp.epsilon * v_l)
    return -G0 * k_r * s_r, -D0 * k_r * w, -G0 * k_l * s_l, -D0 * k_l * w


def _spin_and_forces(
    nu: Sequence[Any], inputs: Inputs, p: Robot, fp: FlexibleParams, m: ModuleType
) -> tuple[Any, Any, Any, Any, Any, Any]:
    """``(ΩR, ΩL, F^x_R, F^y_R, F^x_L, F^y_L)`` at ``nu = ν5`` with massless wheels
    eliminated."""
    u, w, om, om_r, om_l = nu
    chi = massless_indicator(p)
    if any_nonzero(chi):
        centre = wheel_centre_speeds(u, w, om, p, fp.delta, m)
        a_r, a_l = massless_wheel_speeds(u, om, centre, inputs, p, fp, m)
        om_r = chi * a_r + (1.0 - chi) * om_r
        om_l = chi * a_l + (1.0 - chi) * om_l
    fxr, fyr, fxl, fyl = contact_forces((u, w, om, om_r, om_l), p, fp, m)
    if any_nonzero(chi):
        tau_r, tau_l = inputs[0], inputs[1]
        r = p.wheel_radius
        fxr_m = (tau_r - rigid.shaft_friction(om_r, p, m)) / r
        fxl_m = (tau_l - rigid.shaft_friction(om_l, p, m)) / r
        fxr = chi * fxr_m + (1.0 - chi) * fxr
        fxl = chi * fxl_m + (1.0 - chi) * fxl
    return om_r, om_l, fxr, fyr, fxl, fyl


def derivatives(
    s: Sequence[Any] | np.ndarray, inputs: Inputs, p: Robot, fp: FlexibleParams, m: ModuleType = np
) -> tuple[Any, ...]:
    """The continuous right-hand side ``ṡ`` of the state components
    ``s = (x, y, θ, φR, φL, u, w, ω, ΩR, ΩL)`` (docs/models.md, the Newton-Euler equations
    of the module docstring), ε > 0.

    The one formula behind the reference solutions (``solve_ivp``) and the energy checks.
    With ``I_w = 0`` the spin rates are eliminated; the returned ``Ω̇_i`` is then the rolling
    rate ``(u̇ ± bω̇)/r`` (Ω is an output there, recomputed from the state).
    """
    x, y, th, phr, phl, u, w, om, om_r, om_l = s
    tau_r, tau_l, d_v, d_w = inputs
    mass, a, b, r, iw = p.mass, p.com_offset, p.half_track, p.wheel_radius, p.wheel_inertia
    ma = mass * a
    i0 = p.inertia + ma * a
    om_r, om_l, fxr, fyr, fxl, fyl = _spin_and_forces((u, w, om, om_r, om_l), inputs, p, fp, m)
    ud = (d_v + fxr + fxl) / mass + om * w + a * om * om
    rw = fyr + fyl - mass * om * u  # m ẇ + m a ω̇
    ro = d_w + b * (fxr - fxl) - ma * om * u  # m a ẇ + I_0 ω̇
    det = mass * p.inertia  # m I_0 − m² a² = m I_G
    wd = (i0 * rw - ma * ro) / det
    omd = (mass * ro - ma * rw) / det
    chi = massless_indicator(p)
    iw_safe = iw + chi
    spin_r = (tau_r - rigid.shaft_friction(om_r, p, m) - r * fxr) / iw_safe
    spin_l = (tau_l - rigid.shaft_friction(om_l, p, m) - r * fxl) / iw_safe
    if any_nonzero(chi):
        spin_r = chi * (ud + b * omd) / r + (1.0 - chi) * spin_r
        spin_l = chi * (ud - b * omd) / r + (1.0 - chi) * spin_l
    c, s = m.cos(th), m.sin(th)
    return (u * c - w * s, u * s + w * c, om, om_r, om_l, ud, wd, omd, spin_r, spin_l)


def rhs(
    state: np.ndarray, torque: np.ndarray, disturbance: np.ndarray, p: Robot, fp: FlexibleParams
) -> np.ndarray:
    """Batched ``ṡ = f(s, τ, τ_d)``: ``(N, 10), (N, 2), (N, 2) -> (N, 10)`` (ε > 0)."""
    inputs = Inputs(torque[:, 0], torque[:, 1], disturbance[:, 0], disturbance[:, 1])
    return np.stack(derivatives(state.T, inputs, p, fp, np), axis=-1)


def kinetic_energy(u: Any, w: Any, om: Any, om_r: Any, om_l: Any, p: Robot) -> Any:
    """``½ ν5ᵀ M ν5 = ½ m (u² + (w + aω)²) + ½ I_G ω² + ½ I_w (ΩR² + ΩL²)`` [J]."""
    vg = w + p.com_offset * om
    return 0.5 * (
        p.mass * (u * u + vg * vg)
        + p.inertia * om * om
        + p.wheel_inertia * (om_r * om_r + om_l * om_l)
    )


def contact_dissipation(nu: Sequence[Any], p: Robot, fp: FlexibleParams, m: ModuleType = np) -> Any:
    """Power dissipated by the contacts at ``nu = ν5 = (u, w, ω, ΩR, ΩL)``,
    ``−Σ_i (F^x_i s_i + F^y_i w)`` ≥ 0 [W] (docs/models.md, "Flexible model": energy).

    Equals ``Σ_i S_i (G0 s_i² + D0 w²)/(ε V_i)``; non-negative for every state (S_i ≥ 0).
    """
    u, w, om, om_r, om_l = nu
    fxr, fyr, fxl, fyl = contact_forces(nu, p, fp, m)
    _, s_r, s_l = slip_velocities(u, w, om, om_r, om_l, p)
    return -(fxr * s_r + fxl * s_l + (fyr + fyl) * w)


def power_balance(
    nu: Sequence[Any], inputs: Inputs, p: Robot, fp: FlexibleParams, m: ModuleType = np
) -> tuple[Any, Any, Any, Any]:
    """``(wheel power τ·Ω, shaft friction power τ_f·Ω, contact dissipation, disturbance
    power)`` [W] at ``nu = ν5 = (u, w, ω, ΩR, ΩL)`` with the inputs
    ``(τR, τL, d_v, d_ω)``: ``d/dt kinetic_energy = wheel − friction − contact +
    disturbance``.

    With ``I_w = 0`` pass the eliminated spin rates (the plant's states carry them).
    """
    u, w, om, om_r, om_l = nu
    tau_r, tau_l, d_v, d_w = inputs
    fr = rigid.shaft_friction(om_r, p, m) * om_r + rigid.shaft_friction(om_l, p, m) * om_l
    return (
        tau_r * om_r + tau_l * om_l,
        fr,
        contact_dissipation(nu, p, fp, m),
        d_v * u + d_w * om,
    )


def slow_manifold_slip(
    v: Any, om: Any, inputs: Inputs, p: Robot, fp: FlexibleParams, m: ModuleType = np
) -> tuple[Any, Any, Any]:
    """The quasi-steady slip ``µ̄ = (w̄, s̄R, s̄L)`` [m/s] on the slow manifold (LAJD (2021),
    §3.2; docs/models.md, "Flexible model").

    ε × (rigid constraint force) × V / stiffness, from the rigid accelerations
    (``rigid.accelerations``) at the rigid velocities ``(v, ω)``::

        w̄   = −ε m (a ω̇ + v ω) / (D0 (1/V_R + 1/V_L))
        s̄_i = −ε λ^x_i V_i / G0,   λ^x_i = (τ_i − τ_f,i(Ω_i) − I_w Ω̇_i) / r

    with ``Ω_i, Ω̇_i`` the rolling rates and ``V_i`` at ``w = 0``; ``inputs`` the torques as
    applied (saturate them first) and the disturbance. The shaft friction term is included (docs/models.md writes it without
    friction). Grip is not modelled here: valid below the friction limit. The simulated slip
    approaches it to O(ε²) after the boundary layer (tested).
    """
    b, r = p.half_track, p.wheel_radius
    tau_r, tau_l = inputs[0], inputs[1]
    vd, omd = rigid.accelerations(v, om, inputs, p, m)
    om_r, om_l = rigid.wheel_speeds(v, om, p)
    v_r, v_l = wheel_centre_speeds(v, 0.0 * v, om, p, fp.delta, m)
    iw = p.wheel_inertia
    lam_r = (tau_r - rigid.shaft_friction(om_r, p, m) - iw * (vd + b * omd) / r) / r
    lam_l = (tau_l - rigid.shaft_friction(om_l, p, m) - iw * (vd - b * omd) / r) / r
    eps = fp.epsilon
    w_bar = -eps * p.mass * (p.com_offset * omd + v * om) / (D0 * (1.0 / v_r + 1.0 / v_l))
    return w_bar, -eps * lam_r * v_r / G0, -eps * lam_l * v_l / G0


def frenet_rates(
    u: Any, w: Any, omega: Any, alpha: Any, d: Any, kappa: Any, m: ModuleType = np
) -> tuple[Any, Any, Any]:
    """Serret-Frenet kinematics of P0 with lateral slip (LAJD (2021), §2.1; docs/models.md):
    ``(ṡ, ḋ, α̇)``.

    ``ṡ = (u cos α − w sin α)/(1 − κ d)``, ``ḋ = u sin α + w cos α``, ``α̇ = ω − κ ṡ``;
    ``α`` heading relative to the path tangent, ``d`` signed distance (left positive),
    ``κ = κ(s)`` the path curvature. Valid while ``κ d < 1``.
    """
    ca, sa = m.cos(alpha), m.sin(alpha)
    s_dot = (u * ca - w * sa) / (1.0 - kappa * d)
    return s_dot, u * sa + w * ca, omega - kappa * s_dot


def initial_state(pose: np.ndarray, velocity: np.ndarray, p: Robot) -> np.ndarray:
    """No-slip rows ``(x, y, θ, 0, 0, v, 0, ω, (v + bω)/r, (v − bω)/r)`` from ``(N, 3), (N, 2)``."""
    pose = np.atleast_2d(np.asarray(pose, dtype=float))
    vel = np.atleast_2d(np.asarray(velocity, dtype=float))
    n = pose.shape[0]
    v, om = vel[:, 0], vel[:, 1]
    om_r, om_l = rigid.wheel_speeds(v, om, p)
    return np.column_stack([pose, np.zeros((n, 2)), v, np.zeros(n), om, om_r, om_l])
