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

The substep below writes each stage's right-hand side with the tableau's non-zero
coefficients, grouped as shown, rather than as a generic sum over the tableau's arrays (that
would reorder the floating-point sums, and the scalar fast path would pay for it). Stages 2-4
share one form, ``R_i = M ν_n + h c_i f_{i−1}`` with ``a^I_ii = c_i``, and run as one loop over
``c``; stage 5 (the RK4 weights and the implicit corrections) is written out.
"""

from __future__ import annotations

from collections.abc import Sequence
from types import ModuleType
from typing import Any

import numpy as np

from ...params import Robot
from .. import rigid
from ..inputs import Inputs
from .model import (
    D0,
    G0,
    FlexibleParams,
    FlexibleState,
    any_nonzero,
    grip_factors,
    massless_indicator,
    massless_wheel_speeds,
    wheel_centre_speeds,
)

__all__ = ["step_components", "advance", "step"]


def _substep(
    s: Sequence[Any], inputs: Inputs, p: Robot, fp: FlexibleParams, h: float, m: ModuleType
) -> tuple[Any, ...]:
    """One IMEX substep of size ``h`` (module docstring). Components in and out."""
    x, y, th, phr, phl, u, w, om, omr, oml = s
    tau_r, tau_l, d_v, d_w = inputs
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
        rhs: Sequence[Any], g: float, prev: Sequence[Any]
    ) -> tuple[tuple[Any, ...], tuple[Any, Any, Any]]:
        """The stage's velocities ``V_i = (u, w, ω, ΩR, ΩL)`` and contact forces
        ``λ_i = (λ^w, λ^x_R, λ^x_L)`` from ``R_i = rhs`` and ``h a^I_ii = g``, the compliance
        frozen at the previous stage's velocities ``prev``."""
        ru, rw, ro, r_r, r_l = rhs
        su, sw, so, sr, sl = prev
        vr_ = su + b * so
        vl_ = su - b * so
        base = sw * sw + delta2
        v_r = sqrt(vr_ * vr_ + base)
        v_l = sqrt(vl_ * vl_ + base)
        if grip:
            gr, gl = grip_factors((sw, vr_ - r * sr, vl_ - r * sl), (v_r, v_l), p, fp, m)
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
            centre = wheel_centre_speeds(su, sw, so, p, fp.delta, m)
            a_r, a_l = massless_wheel_speeds(su, so, centre, inputs, p, fp, m)
            sr = chi * a_r + (1.0 - chi) * sr
            sl = chi * a_l + (1.0 - chi) * sl
        return (su, sw, so, sr, sl), (lam_w, lam_r, lam_l)

    def forces(vel: Sequence[Any]) -> tuple[Any, ...]:
        """The explicit generalised forces ``f`` (momentum rates without the contact forces)
        at the stage velocities ``vel``."""
        su, sw, so, sr, sl = vel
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
    mom = (mass * u, mass * w + ma * om, ma * w + i0 * om, iw * omr, iw * oml)
    if massless:
        centre = wheel_centre_speeds(u, w, om, p, fp.delta, m)
        a_r, a_l = massless_wheel_speeds(u, om, centre, inputs, p, fp, m)
        omr = chi * a_r + (1.0 - chi) * omr
        oml = chi * a_l + (1.0 - chi) * oml
    hh = 0.5 * h
    # stage 1: the state
    vel: list[Sequence[Any]] = [(u, w, om, omr, oml)]
    f = [forces(vel[0])]
    heading = [th]
    lam = []
    # stages 2-4: R = Mν + h a^E_i,i-1 f_{i-1}, with a^E_i,i-1 = a^I_ii = c_i = (½, ½, 1)
    # (a^I_ij = 0 below the diagonal): each component is m_k + g f_k, as the unrolled
    # tableau writes it, so the loop gives the same numbers
    for g in (hh, hh, h):
        prev = vel[-1]
        v_i, lam_i = solve([mk + g * fk for mk, fk in zip(mom, f[-1])], g, prev)
        heading.append(th + g * prev[2])  # θ at the stage: θ_n + h c_i ω_{i-1}
        vel.append(v_i)
        lam.append(lam_i)
        f.append(forces(v_i))
    # stage 5: R = Mν + h Σ b_E f + h (½ Hᵀλ2 + ½ Hᵀλ3 − ½ Hᵀλ4); a^I_55 = 1/2
    h6, h3 = h / 6.0, h / 3.0
    (lw2, lr2, ll2), (lw3, lr3, ll3), (lw4, lr4, ll4) = lam
    lw = hh * (lw2 + lw3 - lw4)
    lr = hh * (lr2 + lr3 - lr4)
    ll = hh * (ll2 + ll3 - ll4)
    ex_u, ex_w, ex_o, ex_r, ex_l = (  # the explicit part: RK4's weights b_E on the f_i
        mk + h6 * (f1 + f4) + h3 * (f2 + f3) for mk, f1, f2, f3, f4 in zip(mom, *f)
    )
    (u5, w5, o5, r5_, l5_), _ = solve(
        (ex_u + lr + ll, ex_w + lw, ex_o + b * (lr - ll), ex_r - r * lr, ex_l - r * ll),
        hh,
        vel[3],
    )
    # pose and wheel angles: RK4 weights on the stage kinematics
    _, (u2, w2, o2, r2_, l2_), (u3, w3, o3, r3_, l3_), (u4, w4, o4, r4_, l4_) = vel
    c1, c2, c3, c4 = (m.cos(t) for t in heading)
    s1, s2, s3, s4 = (m.sin(t) for t in heading)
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
    s: Sequence[Any],
    inputs: Inputs,
    p: Robot,
    fp: FlexibleParams,
    dt: float,
    n_sub: int,
    m: ModuleType = np,
) -> tuple[Any, ...]:
    """Advance the components ``s`` by ``dt`` in ``n_sub`` IMEX substeps (the inputs held,
    the torques already saturated); the new state by name, a ``FlexibleState``. Floats with
    ``m = math`` or ``(N,)`` arrays with ``numpy``."""
    if n_sub < 1:
        raise ValueError(f"n_sub must be >= 1, got {n_sub}")
    h = dt / n_sub
    for _ in range(n_sub):
        s = _substep(s, inputs, p, fp, h, m)
    return FlexibleState._make(s)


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
    inputs = Inputs(tau[:, 0], tau[:, 1], d[:, 0], d[:, 1])
    return np.stack(step_components(tuple(state.T), inputs, p, fp, dt, n_sub, np), axis=-1)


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
