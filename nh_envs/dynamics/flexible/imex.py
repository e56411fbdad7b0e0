"""The flexible plant's step: an additive (IMEX) Runge-Kutta scheme, *derived* here.

State
    The component tuple ``(x, y, θ, φR, φL, u, w, ω, ΩR, ΩL)`` of :mod:`.model` (floats with
    ``m = math``, the single env's fast path, or ``(N,)`` arrays with ``m = numpy``).
Input
    Saturated wheel torques ``(τR, τL)`` [N m] and the disturbance ``(d_v, d_ω)`` [N, N m],
    held over the step (zero-order hold); the step ``dt`` [s] and the number of substeps.
Parameters
    The robot (``RobotParams`` or ``BatchedRobotParams``) and :class:`.model.FlexibleParams`.

Scheme (the model's matrix form ``M ν̇5 = f(ν5, τ) + Hᵀ λ``, ``H ν5 = −ε C λ``, :mod:`.model`)
-----------------------------------------------------------------------------------------------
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

The substep below is the tableau *unrolled*: each stage's right-hand side is written with the
tableau's non-zero coefficients, grouped as shown, rather than by a loop over the arrays (a
loop would reorder the floating-point sums, and the scalar fast path would pay for it).
"""

from __future__ import annotations

from types import ModuleType
from typing import Any, cast

import numpy as np

from ...params import Robot
from .. import rigid
from .model import (
    D0,
    G0,
    FlexibleParams,
    any_nonzero,
    grip_factors,
    massless_indicator,
    massless_wheel_speeds,
    wheel_centre_speeds,
)

__all__ = ["step_components", "advance", "step"]


def _substep(
    s: tuple[Any, ...],
    tau_r: Any,
    tau_l: Any,
    d_v: Any,
    d_w: Any,
    p: Robot,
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
    chi = massless_indicator(p)
    massless = any_nonzero(chi)
    friction = any_nonzero(p.viscous_friction) or any_nonzero(p.coulomb_friction)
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
    p: Robot,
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


def advance(
    state: np.ndarray,
    tau: np.ndarray,
    p: Robot,
    fp: FlexibleParams,
    dt: float,
    n_sub: int,
    disturbance: np.ndarray | None = None,
) -> np.ndarray:
    """Batched flexible step ``(N, 10) -> (N, 10)``, torques ``tau`` already saturated."""
    d = np.zeros_like(tau) if disturbance is None else np.asarray(disturbance, dtype=float)
    out = cast(Any, step_components)(tuple(state.T), *tau.T, *d.T, p, fp, dt, n_sub, np)
    return np.stack(out, axis=-1)


def step(
    state: np.ndarray,
    torque: np.ndarray,
    p: Robot,
    fp: FlexibleParams,
    dt: float,
    n_sub: int = 2,
    disturbance: np.ndarray | None = None,
) -> np.ndarray:
    """Batched flexible step ``(N, 10) -> (N, 10)``: saturate τ, then the IMEX scheme."""
    state = np.asarray(state, dtype=float)
    tau = rigid.saturate(np.asarray(torque, dtype=float), p)
    return advance(state, tau, p, fp, dt, n_sub, disturbance)
