"""Flexible plant: singularly perturbed wheel slip (ε > 0), reducing to the rigid plant at ε = 0.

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
    ``D = D0/ε``, ``G = G0/ε`` with the normalised ``D0 = G0 = 1 N`` (003 §2).

Model (``shared/spec/models.md``, "Flexible model"; structure of 003 §2, §3.2, the formulas
*derived* there)::

    ẋ = u cos θ − w sin θ,  ẏ = u sin θ + w cos θ,  θ̇ = ω,  φ̇i = Ωi
    σ = (w, sR, sL) = H ν5,  sR = u + bω − rΩR,  sL = u − bω − rΩL          (slip velocities)
    V_R,L = sqrt((u ± bω)² + w² + δ²)                                     (wheel-centre speed)
    F^x_i = −G s_i / V_i,   F^y_i = −D w / V_i                            (creep forces, 003 §2)
    m (u̇ − ω w − a ω²)    = F^x_R + F^x_L + d_v                            (Newton-Euler)
    m (ẇ + a ω̇ + ω u)     = F^y_R + F^y_L
    I_0 ω̇ + m a (ẇ + ω u) = b (F^x_R − F^x_L) + d_ω,   I_0 = I_G + m a²
    I_w Ω̇_i              = τ_i − τ_f,i(Ω_i) − r F^x_i                     (wheel spin)

In matrix form ``M ν̇5 = f(ν5, τ) + Hᵀ λ`` with ``λ = (F^y_R + F^y_L, F^x_R, F^x_L)`` the
contact forces, ``M = diag(m, [[m, m a], [m a, I_0]], I_w, I_w)`` and ``f`` the torques, shaft
friction, disturbance and gyroscopic terms (which do no work). The creep law is
``H ν5 = −ε C λ`` with the compliance ``C = diag(1/(D0 Σ 1/V_i), V_R/G0, V_L/G0)``; at ε = 0
it is the no-slip constraint ``H ν5 = 0`` and ``λ`` its Lagrange multiplier: the rigid model.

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

Integration (:func:`step`): an additive (IMEX) Runge-Kutta scheme, *derived* here
-------------------------------------------------------------------------------------
The non-stiff forces ``f`` (torques, friction, gyroscopic, disturbance) and the kinematics are
integrated with the explicit classical RK4 tableau (the rigid plant's), the contact forces
``λ`` with a stiffly accurate, L-stable singly-diagonal implicit tableau on the same abscissae
``c = (0, ½, ½, 1, 1)``. Stage 1 is the state; stage 5 is the RK4 result (explicit row = RK4's
weights) corrected by the implicit contact force, and is the new state::

    A_E = RK4, b_E = (1/6, 1/3, 1/3, 1/6, 0)
    A_I = [[0], [0, ½], [0, 0, ½], [0, 0, 0, 1], [0, ½, ½, −½, ½]],   b_I = last row

Stage ``i`` solves, with ``R_i = M ν_n + h Σ_j a^E_ij f_j + h Σ_{j<i} a^I_ij Hᵀ λ_j`` known,

    M V_i − h a^I_ii Hᵀ λ_i = R_i,   H V_i + ε C_i λ_i = 0

a saddle-point system linear in ``(V_i, λ_i)``: the scheme is *linearly implicit*, the
compliance ``C_i`` (and the grip factor ``S_i``) frozen at the previous stage. It is solved in
closed form by component-wise elimination (the wheel rows, then a 3×3 system in ``(u, w, ω)``
whose pivots are ``≥ m``, ``≥ h/2`` and ``≥ I_G``): it never divides by ``ε``, ``I_w`` or
``V``, runs on floats and ``(N,)`` arrays alike, and costs four explicit evaluations plus four
eliminations per substep.

Order. Both tableaus satisfy the order-2 conditions and share ``c`` (so the coupling
conditions of order 2 hold); the explicit part alone is RK4. The scheme is second order
uniformly in ε; for the non-stiff motion it is fourth order in the limits ε → 0 (below) and
ε → ∞.

Stability. For the fast linear part ``ν̇ = −(1/ε) M⁻¹HᵀC⁻¹H ν`` (eigenvalues real and ≥ 0, as
``C⁻¹`` is positive diagonal and ``M`` SPD), the scheme's stability function is that of the
implicit tableau, ``R(z) = [1 + z/(1 − z/2) − z/(2(1 − z))]/(1 − z/2)``: ``|R(z)| ≤ 1`` for all
``z ≤ 0`` and ``R(−∞) = 0`` (L-stable). The step size therefore never depends on ε: the creep
forces are dissipative for every ``ε ≥ 0`` and the fast modes are damped, not resolved.
Explicit stability is needed only for the slow dynamics, exactly as in the rigid plant.

Limitation (measured in ``tests/test_flexible.py``). In the stiff regime the slip lands on the
slow manifold, but its O(ε²) lag behind the manifold is not reproduced (the scheme's stiff
limit gives half of it; 2-10 % error at ``h μ`` ≈ 0.5-2). It is invisible in the pose
(≤ 5.3e-5 m against Radau over 10 s at dt = 0.02, 2 substeps, ε ∈ [1e-4, 1e-2]) and in the
slip where it is not tiny, but where a slip crosses zero (|σ| ≈ 3e-6 m/s, 0.05 % of its
peak) it is 10 % off with 2 substeps and 4 % with 4.

Asymptotic preservation (ε = 0). Then ``C_i`` drops out, every stage satisfies ``H V_i = 0``
exactly and ``λ_i`` is the multiplier of the constraint; projecting the stages M-orthogonally
onto ``ker H`` removes ``Hᵀλ``, leaving RK4 on the reduced (rigid) equations written in
momenta ``p = Nᵀ M ν5 = M̄ (v, ω)``. The step equals ``rigid.step`` to round-off (tested),
and for small ε the step is an O(ε) perturbation of it (Tikhonov, tested).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from types import ModuleType
from typing import Any, ClassVar, cast

import numpy as np

from . import rigid
from .plant import Plant

__all__ = [
    "STATE_DIM",
    "D0",
    "G0",
    "FlexibleParams",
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
    "step_components",
    "step",
    "FlexiblePlant",
]

STATE_DIM = 10
X, Y, TH, PHR, PHL, U, WLAT, OM, OMR, OML = range(10)

#: normalised stiffness coefficients (003 §2): D = D0/ε, G = G0/ε [N]
D0 = 1.0
G0 = 1.0

# -- the IMEX tableau (module docstring) ------------------------------------------------
_AE = (
    (),
    (0.5,),
    (0.0, 0.5),
    (0.0, 0.0, 1.0),
    (1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0),
)
# implicit tableau without its (zero) first column: row i holds a^I_{i,2..i}
_AI = (
    (),
    (0.5,),
    (0.0, 0.5),
    (0.0, 0.0, 1.0),
    (0.5, 0.5, -0.5, 0.5),
)


def _flag(value: float | None, name: str) -> None:
    if value is None:
        return
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise ValueError(f"FlexibleParams.{name} must be a real number, got {value!r}")
    if not math.isfinite(float(value)):
        raise ValueError(f"FlexibleParams.{name} must be finite, got {value!r}")


@dataclass(frozen=True, slots=True)
class FlexibleParams:
    """Contact parameters of the flexible plant (validated).

    ``epsilon`` = ε = 1/G = 1/D [1/N]·N (003 §2, with D0 = G0 = 1 N), ``grip`` = µ_f or None
    (friction circle off), ``delta`` = δ [m/s] the regularisation of the wheel-centre speed,
    ``g`` [m/s²] for the normal loads. δ = 0.01 m/s is *chosen*: it reproduces the standstill
    relaxation time of ``models.md`` (≈ 70 ns at ε = 3e-5 on the P3-DX) while changing the
    creep force by < 0.01 % above 0.1 m/s.
    """

    epsilon: float = 3e-5
    grip: float | None = None
    delta: float = 0.01
    g: float = 9.81

    def __post_init__(self) -> None:
        for name in ("epsilon", "grip", "delta", "g"):
            _flag(getattr(self, name), name)
        if self.epsilon < 0:
            raise ValueError(f"FlexibleParams.epsilon must be >= 0, got {self.epsilon!r}")
        if self.delta <= 0:
            raise ValueError(f"FlexibleParams.delta must be > 0, got {self.delta!r}")
        if self.g <= 0:
            raise ValueError(f"FlexibleParams.g must be > 0, got {self.g!r}")
        if self.grip is not None:
            if self.grip <= 0:
                raise ValueError(f"FlexibleParams.grip must be > 0 or None, got {self.grip!r}")
            if self.epsilon == 0:
                raise ValueError(
                    "FlexibleParams.grip needs epsilon > 0 (the rigid limit has no slip to "
                    f"saturate), got grip={self.grip!r} with epsilon=0"
                )


# -- helpers on components ----------------------------------------------------------------
def _clip(x: Any, lo: Any, hi: Any, m: ModuleType) -> Any:
    if m is math:
        return min(max(x, lo), hi)
    return np.minimum(np.maximum(x, lo), hi)


def _massless(p: Any) -> Any:
    """χ = 1 where I_w = 0 (massless wheels), else 0 (float or (N,) array)."""
    return (p.wheel_inertia == 0) * 1.0


def wheel_centre_speeds(
    u: Any, w: Any, om: Any, p: Any, delta: float, m: ModuleType = np
) -> tuple[Any, Any]:
    """``V_R,L = sqrt((u ± bω)² + w² + δ²)`` [m/s] (models.md; 003 §2's "V + δ", smoothed)."""
    vr = u + p.half_track * om
    vl = u - p.half_track * om
    base = w * w + delta * delta
    return m.sqrt(vr * vr + base), m.sqrt(vl * vl + base)


def slip_velocities(u: Any, w: Any, om: Any, om_r: Any, om_l: Any, p: Any) -> tuple[Any, Any, Any]:
    """``σ = H ν5 = (w, sR, sL)`` [m/s]: lateral slip and longitudinal slips (models.md).

    ``sR = u + bω − r ΩR``, ``sL = u − bω − r ΩL``. Floats or ``(N,)`` arrays.
    """
    b, r = p.half_track, p.wheel_radius
    return w, u + b * om - r * om_r, u - b * om - r * om_l


def grip_factors(
    s_r: Any, s_l: Any, w: Any, v_r: Any, v_l: Any, p: Any, fp: FlexibleParams, m: ModuleType = np
) -> tuple[Any, Any]:
    """Friction-circle factors ``S_i = (1 + (|F_i,lin| / µ_f N_i)⁴)^(−1/4)`` (1 with grip off).

    ``|F_i,lin|² = (G0² s_i² + D0² w²) / (ε V_i)²`` and ``N_i = m g / 2`` (module docstring).
    """
    if fp.grip is None:
        return 1.0, 1.0
    fmax = fp.grip * p.mass * fp.g * 0.5
    k = 1.0 / (fp.epsilon * fmax) ** 2
    w2 = (D0 * w) ** 2
    q_r = k * ((G0 * s_r) ** 2 + w2) / (v_r * v_r)
    q_l = k * ((G0 * s_l) ** 2 + w2) / (v_l * v_l)
    return 1.0 / m.sqrt(m.sqrt(1.0 + q_r * q_r)), 1.0 / m.sqrt(m.sqrt(1.0 + q_l * q_l))


def massless_wheel_speeds(
    u: Any,
    om: Any,
    v_r: Any,
    v_l: Any,
    tau_r: Any,
    tau_l: Any,
    p: Any,
    fp: FlexibleParams,
    m: ModuleType = np,
) -> tuple[Any, Any]:
    """Spin rates of massless wheels (I_w = 0), eliminated from the creep law (models.md).

    ``F^x_i = (τ_i − τ_f,i(Ω_i))/r`` and ``r Ω_i = u ± bω + k_i (τ_i − τ_f,i(Ω_i))`` with
    ``k_i = ε V_i / (G0 r)``. Exact in closed form for viscous friction; with Coulomb friction
    three Newton steps, kept in the bracket ``Ω_lin ± k c_c/(r + k c_v)`` (the equation is
    strictly increasing in Ω, so its root is unique and inside it).
    """
    r, b = p.wheel_radius, p.half_track
    cv, cc, osp = p.viscous_friction, p.coulomb_friction, p.coulomb_speed
    out = []
    for roll, vi, tau in ((u + b * om, v_r, tau_r), (u - b * om, v_l, tau_l)):
        k = fp.epsilon * vi / (G0 * r)
        slope = r + k * cv
        om_lin = (roll + k * tau) / slope
        if _any(cc):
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
    u: Any,
    w: Any,
    om: Any,
    om_r: Any,
    om_l: Any,
    p: Any,
    fp: FlexibleParams,
    m: ModuleType = np,
) -> tuple[Any, Any, Any, Any]:
    """Creep forces ``(F^x_R, F^y_R, F^x_L, F^y_L)`` [N] in body axes (003 §2, models.md).

    ``F^x_i = −S_i (G0/ε) s_i / V_i``, ``F^y_i = −S_i (D0/ε) w / V_i`` (``S_i`` =
    :func:`grip_factors`). Needs ε > 0 (at ε = 0 they are constraint forces: see
    :func:`slow_manifold_slip`). With ``I_w = 0`` the state's ``Ω`` is ignored: the wheel
    speeds are eliminated (:func:`massless_wheel_speeds` needs the torques, so this function
    assumes they are already consistent, as in any state the plant returns).
    """
    v_r, v_l = wheel_centre_speeds(u, w, om, p, fp.delta, m)
    _, s_r, s_l = slip_velocities(u, w, om, om_r, om_l, p)
    g_r, g_l = grip_factors(s_r, s_l, w, v_r, v_l, p, fp, m)
    k_r = g_r / (fp.epsilon * v_r)
    k_l = g_l / (fp.epsilon * v_l)
    return -G0 * k_r * s_r, -D0 * k_r * w, -G0 * k_l * s_l, -D0 * k_l * w


def _spin_and_forces(
    u: Any,
    w: Any,
    om: Any,
    om_r: Any,
    om_l: Any,
    tau_r: Any,
    tau_l: Any,
    p: Any,
    fp: FlexibleParams,
    m: ModuleType,
) -> tuple[Any, Any, Any, Any, Any, Any]:
    """``(ΩR, ΩL, F^x_R, F^y_R, F^x_L, F^y_L)`` with massless wheels eliminated."""
    chi = _massless(p)
    if _any(chi):
        v_r, v_l = wheel_centre_speeds(u, w, om, p, fp.delta, m)
        a_r, a_l = massless_wheel_speeds(u, om, v_r, v_l, tau_r, tau_l, p, fp, m)
        om_r = chi * a_r + (1.0 - chi) * om_r
        om_l = chi * a_l + (1.0 - chi) * om_l
    fxr, fyr, fxl, fyl = contact_forces(u, w, om, om_r, om_l, p, fp, m)
    if _any(chi):
        r = p.wheel_radius
        fxr_m = (tau_r - rigid.shaft_friction(om_r, p, m)) / r
        fxl_m = (tau_l - rigid.shaft_friction(om_l, p, m)) / r
        fxr = chi * fxr_m + (1.0 - chi) * fxr
        fxl = chi * fxl_m + (1.0 - chi) * fxl
    return om_r, om_l, fxr, fyr, fxl, fyl


def derivatives(
    x: Any,
    y: Any,
    th: Any,
    phr: Any,
    phl: Any,
    u: Any,
    w: Any,
    om: Any,
    om_r: Any,
    om_l: Any,
    tau_r: Any,
    tau_l: Any,
    d_v: Any,
    d_w: Any,
    p: Any,
    fp: FlexibleParams,
    m: ModuleType = np,
) -> tuple[Any, ...]:
    """The continuous right-hand side ``ṡ`` (models.md, Newton-Euler above), ε > 0.

    The one formula behind the reference solutions (``solve_ivp``) and the energy checks.
    With ``I_w = 0`` the spin rates are eliminated; the returned ``Ω̇_i`` is then the rolling
    rate ``(u̇ ± bω̇)/r`` (Ω is an output there, recomputed from the state).
    """
    mass, a, b, r, iw = p.mass, p.com_offset, p.half_track, p.wheel_radius, p.wheel_inertia
    ma = mass * a
    i0 = p.inertia + ma * a
    om_r, om_l, fxr, fyr, fxl, fyl = _spin_and_forces(u, w, om, om_r, om_l, tau_r, tau_l, p, fp, m)
    ud = (d_v + fxr + fxl) / mass + om * w + a * om * om
    rw = fyr + fyl - mass * om * u  # m ẇ + m a ω̇
    ro = d_w + b * (fxr - fxl) - ma * om * u  # m a ẇ + I_0 ω̇
    det = mass * p.inertia  # m I_0 − m² a² = m I_G
    wd = (i0 * rw - ma * ro) / det
    omd = (mass * ro - ma * rw) / det
    chi = _massless(p)
    iw_safe = iw + chi
    spin_r = (tau_r - rigid.shaft_friction(om_r, p, m) - r * fxr) / iw_safe
    spin_l = (tau_l - rigid.shaft_friction(om_l, p, m) - r * fxl) / iw_safe
    if _any(chi):
        spin_r = chi * (ud + b * omd) / r + (1.0 - chi) * spin_r
        spin_l = chi * (ud - b * omd) / r + (1.0 - chi) * spin_l
    c, s = m.cos(th), m.sin(th)
    return (u * c - w * s, u * s + w * c, om, om_r, om_l, ud, wd, omd, spin_r, spin_l)


def rhs(
    state: np.ndarray, torque: np.ndarray, disturbance: np.ndarray, p: Any, fp: FlexibleParams
) -> np.ndarray:
    """Batched ``ṡ = f(s, τ, τ_d)``: ``(N, 10), (N, 2), (N, 2) -> (N, 10)`` (ε > 0)."""
    out = cast(Any, derivatives)(*state.T, *torque.T, *disturbance.T, p, fp, np)
    return np.stack(out, axis=-1)


def kinetic_energy(u: Any, w: Any, om: Any, om_r: Any, om_l: Any, p: Any) -> Any:
    """``½ ν5ᵀ M ν5 = ½ m (u² + (w + aω)²) + ½ I_G ω² + ½ I_w (ΩR² + ΩL²)`` [J]."""
    vg = w + p.com_offset * om
    return 0.5 * (
        p.mass * (u * u + vg * vg)
        + p.inertia * om * om
        + p.wheel_inertia * (om_r * om_r + om_l * om_l)
    )


def contact_dissipation(
    u: Any, w: Any, om: Any, om_r: Any, om_l: Any, p: Any, fp: FlexibleParams, m: ModuleType = np
) -> Any:
    """Power dissipated by the contacts, ``−Σ_i (F^x_i s_i + F^y_i w)`` ≥ 0 [W] (models.md).

    Equals ``Σ_i S_i (G0 s_i² + D0 w²)/(ε V_i)``; non-negative for every state (S_i ≥ 0).
    """
    fxr, fyr, fxl, fyl = contact_forces(u, w, om, om_r, om_l, p, fp, m)
    _, s_r, s_l = slip_velocities(u, w, om, om_r, om_l, p)
    return -(fxr * s_r + fxl * s_l + (fyr + fyl) * w)


def power_balance(
    u: Any,
    w: Any,
    om: Any,
    om_r: Any,
    om_l: Any,
    tau_r: Any,
    tau_l: Any,
    p: Any,
    fp: FlexibleParams,
    d_v: Any = 0.0,
    d_w: Any = 0.0,
    m: ModuleType = np,
) -> tuple[Any, Any, Any, Any]:
    """``(wheel power τ·Ω, shaft friction power τ_f·Ω, contact dissipation, disturbance
    power)`` [W]: ``d/dt kinetic_energy = wheel − friction − contact + disturbance``.

    With ``I_w = 0`` pass the eliminated spin rates (the plant's states carry them).
    """
    fr = rigid.shaft_friction(om_r, p, m) * om_r + rigid.shaft_friction(om_l, p, m) * om_l
    return (
        tau_r * om_r + tau_l * om_l,
        fr,
        contact_dissipation(u, w, om, om_r, om_l, p, fp, m),
        d_v * u + d_w * om,
    )


def slow_manifold_slip(
    v: Any,
    om: Any,
    tau_r: Any,
    tau_l: Any,
    p: Any,
    fp: FlexibleParams,
    d_v: Any = 0.0,
    d_w: Any = 0.0,
    m: ModuleType = np,
) -> tuple[Any, Any, Any]:
    """The quasi-steady slip ``µ̄ = (w̄, s̄R, s̄L)`` [m/s] on the slow manifold (models.md, 003 §3.2).

    ε × (rigid constraint force) × V / stiffness, from the rigid accelerations
    (``rigid.accelerations``) at the rigid velocities ``(v, ω)``::

        w̄   = −ε m (a ω̇ + v ω) / (D0 (1/V_R + 1/V_L))
        s̄_i = −ε λ^x_i V_i / G0,   λ^x_i = (τ_i − τ_f,i(Ω_i) − I_w Ω̇_i) / r

    with ``Ω_i, Ω̇_i`` the rolling rates and ``V_i`` at ``w = 0``. Torques as applied
    (saturate them first). The shaft friction term is included (models.md writes it without
    friction). Grip is not modelled here: valid below the friction limit. The simulated slip
    approaches it to O(ε²) after the boundary layer (tested).
    """
    b, r = p.half_track, p.wheel_radius
    vd, omd = rigid.accelerations(v, om, tau_r, tau_l, d_v, d_w, p, m)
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
    """Serret-Frenet kinematics of P0 with lateral slip (models.md; 003 §2.1): ``(ṡ, ḋ, α̇)``.

    ``ṡ = (u cos α − w sin α)/(1 − κ d)``, ``ḋ = u sin α + w cos α``, ``α̇ = ω − κ ṡ``;
    ``α`` heading relative to the path tangent, ``d`` signed distance (left positive),
    ``κ = κ(s)`` the path curvature. Valid while ``κ d < 1``.
    """
    ca, sa = m.cos(alpha), m.sin(alpha)
    s_dot = (u * ca - w * sa) / (1.0 - kappa * d)
    return s_dot, u * sa + w * ca, omega - kappa * s_dot


def initial_state(pose: np.ndarray, velocity: np.ndarray, p: Any) -> np.ndarray:
    """No-slip rows ``(x, y, θ, 0, 0, v, 0, ω, (v + bω)/r, (v − bω)/r)`` from ``(N, 3), (N, 2)``."""
    pose = np.atleast_2d(np.asarray(pose, dtype=float))
    vel = np.atleast_2d(np.asarray(velocity, dtype=float))
    n = pose.shape[0]
    v, om = vel[:, 0], vel[:, 1]
    om_r, om_l = rigid.wheel_speeds(v, om, p)
    return np.column_stack([pose, np.zeros((n, 2)), v, np.zeros(n), om, om_r, om_l])


# -- the integrator -----------------------------------------------------------------------
def _any(x: Any) -> bool:
    if type(x) is float:
        return x != 0.0
    return bool(np.any(x))


def _substep(
    s: tuple[Any, ...],
    tau_r: Any,
    tau_l: Any,
    d_v: Any,
    d_w: Any,
    p: Any,
    fp: FlexibleParams,
    h: float,
    m: ModuleType,
) -> tuple[Any, ...]:
    """One IMEX substep of size ``h`` (module docstring), unrolled. Components in and out."""
    x, y, th, phr, phl, u, w, om, omr, oml = s
    mass, a, b, r, iw = p.mass, p.com_offset, p.half_track, p.wheel_radius, p.wheel_inertia
    ma = mass * a
    i0 = p.inertia + ma * a
    eps, delta2 = fp.epsilon, fp.delta * fp.delta
    grip = fp.grip is not None
    chi = _massless(p)
    massless = _any(chi)
    friction = _any(p.viscous_friction) or _any(p.coulomb_friction)
    rr = r * r
    bb = b * b
    sqrt = m.sqrt

    def solve(
        ru: Any,
        rw: Any,
        ro: Any,
        r_r: Any,
        r_l: Any,
        g: float,
        su: Any,
        sw: Any,
        so: Any,
        sr: Any,
        sl: Any,
    ) -> tuple[Any, ...]:
        # compliance frozen at the previous stage (su, sw, so, sr, sl)
        vr_ = su + b * so
        vl_ = su - b * so
        base = sw * sw + delta2
        v_r = sqrt(vr_ * vr_ + base)
        v_l = sqrt(vl_ * vl_ + base)
        if grip:
            gr, gl = grip_factors(vr_ - r * sr, vl_ - r * sl, sw, v_r, v_l, p, fp, m)
            e_r = eps * v_r / (G0 * gr)
            e_l = eps * v_l / (G0 * gl)
            c_w = eps / (D0 * (gr / v_r + gl / v_l))
        else:
            e_r = eps * v_r / G0
            e_l = eps * v_l / G0
            c_w = eps * v_r * v_l / (D0 * (v_r + v_l))
        # wheel rows: λ^x_i = α_i + β_i (u ± bω)
        den_r = g * rr + iw * e_r
        den_l = g * rr + iw * e_l
        al_r = r * r_r / den_r
        al_l = r * r_l / den_l
        be_r = -iw / den_r
        be_l = -iw / den_l
        bp = be_r + be_l
        bm = be_r - be_l
        # 3x3 system in (u, w, ω); pivots >= m, >= g, >= I_G
        a11 = mass - g * bp
        a13 = -g * b * bm
        a22 = c_w * mass + g
        a23 = c_w * ma
        r1 = ru + g * (al_r + al_l)
        r2 = c_w * rw
        r3 = ro + g * b * (al_r - al_l)
        piv = i0 - g * bb * bp - ma * a23 / a22 - a13 * a13 / a11
        so = (r3 - ma * r2 / a22 - a13 * r1 / a11) / piv
        su = (r1 - a13 * so) / a11
        sw = (r2 - a23 * so) / a22
        lam_w = (mass * sw + ma * so - rw) / g
        roll_r = su + b * so
        roll_l = su - b * so
        lam_r = al_r + be_r * roll_r
        lam_l = al_l + be_l * roll_l
        sr = (roll_r + e_r * lam_r) / r
        sl = (roll_l + e_l * lam_l) / r
        if massless:
            v_r, v_l = wheel_centre_speeds(su, sw, so, p, fp.delta, m)
            a_r, a_l = massless_wheel_speeds(su, so, v_r, v_l, tau_r, tau_l, p, fp, m)
            sr = chi * a_r + (1.0 - chi) * sr
            sl = chi * a_l + (1.0 - chi) * sl
        return su, sw, so, sr, sl, lam_w, lam_r, lam_l

    def forces(su: Any, sw: Any, so: Any, sr: Any, sl: Any) -> tuple[Any, ...]:
        # explicit generalised forces f (momentum rates without the contact forces)
        if friction:
            f_r = tau_r - rigid.shaft_friction(sr, p, m)
            f_l = tau_l - rigid.shaft_friction(sl, p, m)
        else:
            f_r, f_l = tau_r, tau_l
        fu = d_v + mass * so * sw + ma * so * so
        fo = d_w - ma * so * su
        if massless:
            fu = fu + chi * (f_r + f_l) / r
            fo = fo + chi * b * (f_r - f_l) / r
            f_r = (1.0 - chi) * f_r
            f_l = (1.0 - chi) * f_l
        return fu, -mass * so * su, fo, f_r, f_l

    # momenta of the state, M ν_n
    m_u = mass * u
    m_w = mass * w + ma * om
    m_o = ma * w + i0 * om
    m_r = iw * omr
    m_l = iw * oml
    if massless:
        v_r, v_l = wheel_centre_speeds(u, w, om, p, fp.delta, m)
        a_r, a_l = massless_wheel_speeds(u, om, v_r, v_l, tau_r, tau_l, p, fp, m)
        omr = chi * a_r + (1.0 - chi) * omr
        oml = chi * a_l + (1.0 - chi) * oml
    hh = 0.5 * h
    # stage 1: the state
    f1u, f1w, f1o, f1r, f1l = forces(u, w, om, omr, oml)
    c1, s1 = m.cos(th), m.sin(th)
    # stage 2: R = Mν + h/2 f1; a^I_22 = 1/2
    u2, w2, o2, r2_, l2_, lw2, lr2, ll2 = solve(
        m_u + hh * f1u,
        m_w + hh * f1w,
        m_o + hh * f1o,
        m_r + hh * f1r,
        m_l + hh * f1l,
        hh,
        u,
        w,
        om,
        omr,
        oml,
    )
    f2u, f2w, f2o, f2r, f2l = forces(u2, w2, o2, r2_, l2_)
    th2 = th + hh * om
    c2, s2 = m.cos(th2), m.sin(th2)
    # stage 3: R = Mν + h/2 f2; a^I_33 = 1/2 (a^I_32 = 0)
    u3, w3, o3, r3_, l3_, lw3, lr3, ll3 = solve(
        m_u + hh * f2u,
        m_w + hh * f2w,
        m_o + hh * f2o,
        m_r + hh * f2r,
        m_l + hh * f2l,
        hh,
        u2,
        w2,
        o2,
        r2_,
        l2_,
    )
    f3u, f3w, f3o, f3r, f3l = forces(u3, w3, o3, r3_, l3_)
    th3 = th + hh * o2
    c3, s3 = m.cos(th3), m.sin(th3)
    # stage 4: R = Mν + h f3; a^I_44 = 1
    u4, w4, o4, r4_, l4_, lw4, lr4, ll4 = solve(
        m_u + h * f3u,
        m_w + h * f3w,
        m_o + h * f3o,
        m_r + h * f3r,
        m_l + h * f3l,
        h,
        u3,
        w3,
        o3,
        r3_,
        l3_,
    )
    f4u, f4w, f4o, f4r, f4l = forces(u4, w4, o4, r4_, l4_)
    th4 = th + h * o3
    c4, s4 = m.cos(th4), m.sin(th4)
    # stage 5: R = Mν + h Σ b_E f + h (½ Hᵀλ2 + ½ Hᵀλ3 − ½ Hᵀλ4); a^I_55 = 1/2
    h6, h3 = h / 6.0, h / 3.0
    lw = hh * (lw2 + lw3 - lw4)
    lr = hh * (lr2 + lr3 - lr4)
    ll = hh * (ll2 + ll3 - ll4)
    u5, w5, o5, r5_, l5_, _, _, _ = solve(
        m_u + h6 * (f1u + f4u) + h3 * (f2u + f3u) + lr + ll,
        m_w + h6 * (f1w + f4w) + h3 * (f2w + f3w) + lw,
        m_o + h6 * (f1o + f4o) + h3 * (f2o + f3o) + b * (lr - ll),
        m_r + h6 * (f1r + f4r) + h3 * (f2r + f3r) - r * lr,
        m_l + h6 * (f1l + f4l) + h3 * (f2l + f3l) - r * ll,
        hh,
        u4,
        w4,
        o4,
        r4_,
        l4_,
    )
    # pose and wheel angles: RK4 weights on the stage kinematics
    x = (
        x
        + h6 * (u * c1 - w * s1 + u4 * c4 - w4 * s4)
        + h3 * (u2 * c2 - w2 * s2 + u3 * c3 - w3 * s3)
    )
    y = (
        y
        + h6 * (u * s1 + w * c1 + u4 * s4 + w4 * c4)
        + h3 * (u2 * s2 + w2 * c2 + u3 * s3 + w3 * c3)
    )
    th = th + h6 * (om + o4) + h3 * (o2 + o3)
    phr = phr + h6 * (omr + r4_) + h3 * (r2_ + r3_)
    phl = phl + h6 * (oml + l4_) + h3 * (l2_ + l3_)
    return (x, y, th, phr, phl, u5, w5, o5, r5_, l5_)


def step_components(
    s: tuple[Any, ...],
    tau_r: Any,
    tau_l: Any,
    d_v: Any,
    d_w: Any,
    p: Any,
    fp: FlexibleParams,
    dt: float,
    n_sub: int,
    m: ModuleType = np,
) -> tuple[Any, ...]:
    """Advance the component tuple ``s`` by ``dt`` in ``n_sub`` IMEX substeps (torques held,
    already saturated). Floats with ``m = math`` or ``(N,)`` arrays with ``numpy``."""
    if n_sub < 1:
        raise ValueError(f"n_sub must be >= 1, got {n_sub}")
    h = dt / n_sub
    for _ in range(n_sub):
        s = _substep(s, tau_r, tau_l, d_v, d_w, p, fp, h, m)
    return s


def step(
    state: np.ndarray,
    torque: np.ndarray,
    p: Any,
    fp: FlexibleParams,
    dt: float,
    n_sub: int = 2,
    disturbance: np.ndarray | None = None,
) -> np.ndarray:
    """Batched flexible step ``(N, 10) -> (N, 10)``: saturate τ, then the IMEX scheme."""
    state = np.asarray(state, dtype=float)
    tau = rigid.saturate(np.asarray(torque, dtype=float), p)
    d = np.zeros_like(tau) if disturbance is None else np.asarray(disturbance, dtype=float)
    out = cast(Any, step_components)(tuple(state.T), *tau.T, *d.T, p, fp, dt, n_sub, np)
    return np.stack(out, axis=-1)


class FlexiblePlant(Plant):
    """The ε-slip plant of :mod:`nh_envs.dynamics.flexible` (IMEX RK4/L-stable, substeps).

    Options: ``epsilon`` (ε ≥ 0; 0 is the rigid plant), ``grip`` (µ_f or None) and ``delta``
    (δ [m/s], 0.01 by default: see :class:`FlexibleParams`).
    """

    name = "flexible"
    state_dim = STATE_DIM
    options: ClassVar[dict[str, Any]] = {"epsilon": 3e-5, "grip": None, "delta": 0.01}

    #: substeps per control period when ``n_substeps`` is None. Two (h = 10 ms at dt = 0.02)
    #: keep the step within 2x the rigid step; against Radau over 10 s the position error is
    #: <= 5.3e-5 m for ε in [1e-4, 1e-2]. The slip is within 5 % wherever |σ| > 1e-6 with 4
    #: substeps; with 2, one sample at ε = 1e-3 where |w| = 2.9e-6 m/s is 10 % off
    #: (``tests/test_flexible.py``).
    default_substeps: ClassVar[int] = 2

    def __init__(self, n_substeps: int | None = None, **options: Any) -> None:
        super().__init__(n_substeps, **options)
        self.params = FlexibleParams(
            epsilon=float(self.config["epsilon"]),
            grip=None if self.config["grip"] is None else float(self.config["grip"]),
            delta=float(self.config["delta"]),
        )

    def substeps(self, robot: Any = None) -> int:
        """Substeps per control period: ``n_substeps``, or :attr:`default_substeps`."""
        return self.default_substeps if self.n_substeps is None else self.n_substeps

    def initial_state(self, pose: np.ndarray, velocity: np.ndarray, robot: Any) -> np.ndarray:
        return initial_state(pose, velocity, robot)

    def step(
        self, state: np.ndarray, torque: np.ndarray, disturbance: np.ndarray, robot: Any, dt: float
    ) -> np.ndarray:
        return step(state, torque, robot, self.params, dt, self.substeps(robot), disturbance)

    def observe(self, state: np.ndarray, robot: Any) -> dict[str, np.ndarray]:
        u, w, om, om_r, om_l = (state[:, k] for k in (U, WLAT, OM, OMR, OML))
        _, s_r, s_l = slip_velocities(u, w, om, om_r, om_l, robot)
        return {
            "velocity": np.stack([u, om], axis=-1),
            "wheel_speeds": np.stack([om_r, om_l], axis=-1),
            "slip": np.stack([w, s_r, s_l], axis=-1),
        }

    def step_scalar(
        self,
        s: tuple[float, ...],
        torque: tuple[float, float],
        disturbance: tuple[float, float],
        robot: Any,
        dt: float,
    ) -> tuple[float, ...]:
        tr, tl = rigid.saturate_scalar(torque, robot)
        return step_components(
            s,
            tr,
            tl,
            disturbance[0],
            disturbance[1],
            robot,
            self.params,
            dt,
            self.substeps(robot),
            math,
        )

    def observe_scalar(self, s: tuple[float, ...], robot: Any) -> tuple[float, ...]:
        u, w, om, om_r, om_l = s[U], s[WLAT], s[OM], s[OMR], s[OML]
        _, s_r, s_l = slip_velocities(u, w, om, om_r, om_l, robot)
        return (u, om, om_r, om_l, w, s_r, s_l)


def reference_solution(
    state0: np.ndarray,
    torques: np.ndarray,
    p: Any,
    fp: FlexibleParams,
    dt: float,
    disturbances: np.ndarray | None = None,
    rtol: float = 1e-9,
    atol: float = 1e-10,
) -> tuple[np.ndarray, int]:
    """``scipy.integrate.solve_ivp(method="Radau")`` on :func:`derivatives`, torque held (ZOH).

    One robot: ``state0 (10,)``, ``torques (K, 2)`` (saturated here) applied over successive
    intervals of ``dt``; the integrator restarts at each interval, so the torque jumps are
    resolved exactly. Returns the states at the ``K + 1`` sample times and the number of
    right-hand-side evaluations. The reference of the tests and the benchmark (needs scipy,
    imported here; ε > 0). The Jacobian is by finite differences, one vectorised call.
    """
    from scipy.integrate import solve_ivp

    tau = rigid.saturate(np.asarray(torques, dtype=float), p)
    dist = np.zeros_like(tau) if disturbances is None else np.asarray(disturbances, dtype=float)
    s = np.asarray(state0, dtype=float).copy()
    out = [s.copy()]
    nfev = 0
    for k in range(tau.shape[0]):
        args = (float(tau[k, 0]), float(tau[k, 1]), float(dist[k, 0]), float(dist[k, 1]))

        def fun(t: float, z: np.ndarray, args: tuple[float, ...] = args) -> list[float]:
            return list(cast(Any, derivatives)(*(float(c) for c in z), *args, p, fp, math))

        def jac(t: float, z: np.ndarray, args: tuple[float, ...] = args) -> np.ndarray:
            hs = 1e-7 * np.maximum(np.abs(z), 1e-3)
            zz = z[:, None] + np.diag(hs)
            zz = np.concatenate([z[:, None], zz], axis=1)
            f = np.array(cast(Any, derivatives)(*zz, *args, p, fp, np))
            return (f[:, 1:] - f[:, :1]) / hs

        sol = solve_ivp(fun, (0.0, dt), s, method="Radau", rtol=rtol, atol=atol, jac=jac)
        if not sol.success:
            raise RuntimeError(f"solve_ivp failed in interval {k}: {sol.message}")
        nfev += int(sol.nfev) + int(sol.njev) * (STATE_DIM + 1)
        s = sol.y[:, -1].copy()
        out.append(s.copy())
    return np.array(out), nfev
