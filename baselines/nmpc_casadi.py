"""The CasADi side of the NMPC baselines: the plant's own rigid model on symbols, and the NLP.

Only :mod:`baselines.nmpc` imports this module, and only when an MPC is built: CasADi is the
optional extra ``nh-envs[mpc]``.

Prediction model
    The rigid plant's own formula. :func:`nh_envs.dynamics.rigid.derivatives` is written on
    components with the math library ``m`` passed in (``math`` or ``numpy``);
    :data:`CASADI_MATH` is a third such library (CasADi's ``cos``, ``sin``, ``tanh``), so the
    same lines build the symbolic right-hand side, and
    :func:`nh_envs.dynamics.integrators.rk4_substeps` (the plant's RK4) integrates it. Nothing
    is re-derived: ``tests/test_nmpc.py`` checks one CasADi step against the plant's step to
    1e-12. The reduced state is ``s = (x, y, θ, v, ω)``: the wheel angles ``φR, φL`` do not
    feed back into the other components, so the same RK4 on five components gives the same
    numbers for them as the plant's seven-component step.

Optimal control problem, solved by IPOPT (Wächter & Biegler 2006) through CasADi (Andersson et al. 2019) (Rawlings, Mayne & Diehl, *Model Predictive Control: Theory,
Computation, and Design*, 2nd ed., 2017, §1.2 and §8.5 (multiple shooting)), on the grid
``h_0 = dt`` (the control period: the first interval is exactly the plant's step) then
``h_k = step`` up to the horizon ``T``::

    min  Σ_{k=1..N} w_k [ q_p ‖p_k − p_r,k‖² + 2 q_θ (1 − cos(θ_k − θ_r,k))
                           + q_v (v_k − v_r,k)² + q_ω (ω_k − ω_r,k)² ]
         + Σ_{k=0..N−1} w_k r_τ ‖(τ_k − τ_ff,k)/τ_max‖²  +  r_Δ ‖(τ_k − τ_{k−1})/τ_max‖²
    s.t. s_0 = ŝ,   s_{k+1} = RK4_{h_k}(s_k, τ_k + d̂)          (multiple shooting)
         −τ_max ≤ τ_k ≤ τ_max

``w_k = h_k / step`` (a stage weighs by its length), the last state stage times ``terminal``;
``τ_{−1}`` is the torque applied last; ``d̂`` a constant input-torque disturbance
(``nmpc_offset_free``; zero for ``nmpc``). The reference over the horizon is extrapolated from
the measured reference sample (the information every baseline has: pose, ``v_r, ω_r`` and their
rates), as the reference unicycle ``v_r(t) = v_r + v̇_r t``,
``ω_r(t) = ω_r + ω̇_r t + ω̈_r t²/2``, integrated by the same RK4; ``τ_ff,k`` is the nominal
inverse dynamics (:func:`nh_envs.dynamics.rigid.inverse_dynamics`) along it.
"""

from __future__ import annotations

import math
import types
from collections.abc import Sequence
from functools import lru_cache
from typing import Any

import casadi as ca

from nh_envs.dynamics import rigid
from nh_envs.dynamics.inputs import Inputs
from nh_envs.dynamics.integrators import rk4_substeps

__all__ = [
    "CASADI_MATH",
    "N_STATE",
    "N_REF",
    "model_derivatives",
    "model_step",
    "reference_derivatives",
    "MPCProblem",
    "build_problem",
]

#: the math library of :mod:`nh_envs.dynamics.rigid` on CasADi symbols (``m = math | numpy``
#: extended to CasADi)
CASADI_MATH = types.ModuleType("casadi_math", "cos, sin and tanh of CasADi, as rigid's m")
CASADI_MATH.cos = ca.cos  # type: ignore[attr-defined]
CASADI_MATH.sin = ca.sin  # type: ignore[attr-defined]
CASADI_MATH.tanh = ca.tanh  # type: ignore[attr-defined]

N_STATE = 5  # (x, y, θ, v, ω)
#: the reference sample: (x_r, y_r, θ_r, v_r, ω_r, v̇_r, ω̇_r, ω̈_r)
N_REF = 8


def model_derivatives(s: Sequence[Any], tau_r: Any, tau_l: Any, p: Any, m: Any) -> tuple[Any, ...]:
    """``ṡ`` of the reduced state ``s = (x, y, θ, v, ω)``: the components of
    :func:`nh_envs.dynamics.rigid.derivatives` (no generalised disturbance: it is unknown)."""
    x, y, th, v, w = s
    d = rigid.derivatives((x, y, th, 0.0, 0.0, v, w), Inputs(tau_r, tau_l, 0.0, 0.0), p, m)
    return d[0], d[1], d[2], d[5], d[6]


def model_step(
    s: Sequence[Any], tau_r: Any, tau_l: Any, p: Any, h: float, n_sub: int, m: Any = CASADI_MATH
) -> tuple[Any, ...]:
    """The rigid plant's RK4 step of the reduced state (``n_sub`` substeps over ``h``)."""
    return rk4_substeps(model_derivatives, tuple(s), h, n_sub, tau_r, tau_l, p, m)


def reference_derivatives(
    s: Sequence[Any], vr: Any, wr: Any, dvr: Any, dwr: Any, ddwr: Any, m: Any
) -> tuple[Any, ...]:
    """The reference unicycle ``s = (x_r, y_r, θ_r, t)`` with ``v_r(t) = v_r + v̇_r t``,
    ``ω_r(t) = ω_r + ω̇_r t + ω̈_r t²/2`` (module docstring): ``(ẋ_r, ẏ_r, θ̇_r, ṫ)``."""
    _, _, th, t = s
    v = vr + dvr * t
    return v * m.cos(th), v * m.sin(th), wr + dwr * t + 0.5 * ddwr * t * t, 1.0


class MPCProblem:
    """The NLP of the module docstring for one nominal robot, grid and weights, with its
    solver. Decision vector ``[vec(S) (5 × (N+1)), vec(T) (2 × N)]``, parameter
    ``[ŝ (5), reference sample (8), τ_{−1} (2), d̂ (2)]``."""

    def __init__(
        self,
        robot: Any,
        grid: tuple[float, ...],
        n_sub: int,
        weights: tuple[float, ...],
        solver: str,
        max_iter: int,
        tol: float,
    ) -> None:
        q_p, q_th, q_v, q_w, r_tau, r_rate, terminal = weights
        lim = float(robot.torque_limit)  # torques enter the cost relative to the limit
        n = len(grid)
        self.grid, self.n = grid, n
        self.times = tuple(sum(grid[:k]) for k in range(n + 1))
        S = ca.SX.sym("S", N_STATE, n + 1)
        U = ca.SX.sym("U", 2, n)
        P = ca.SX.sym("P", N_STATE + N_REF + 4)
        s0, ref, u_prev, dist = P[:5], P[5:13], P[13:15], P[15:17]
        g = [S[:, 0] - s0]
        cost: Any = 0
        rs = (ref[0], ref[1], ref[2], 0.0)  # reference pose and its time
        rate = tuple(ref[i] for i in range(3, 8))
        prev = u_prev
        for k, h in enumerate(grid):
            sk = tuple(S[i, k] for i in range(N_STATE))
            nxt = model_step(sk, U[0, k] + dist[0], U[1, k] + dist[1], robot, h, n_sub)
            g.append(S[:, k + 1] - ca.vertcat(*nxt))
            # the reference at the start of the interval: its feed-forward torque
            t0 = rs[3]
            vr0, wr0 = rate[0] + rate[2] * t0, rate[1] + rate[3] * t0 + 0.5 * rate[4] * t0 * t0
            dwr0 = rate[3] + rate[4] * t0
            ff = rigid.inverse_dynamics(vr0, wr0, rate[2], dwr0, robot, m=CASADI_MATH)
            rs = rk4_substeps(reference_derivatives, rs, h, 1, *rate, CASADI_MATH)
            t1 = rs[3]
            vr1 = rate[0] + rate[2] * t1
            wr1 = rate[1] + rate[3] * t1 + 0.5 * rate[4] * t1 * t1
            wk = h / grid[-1]
            wx = wk * (terminal if k == n - 1 else 1.0)
            e = S[:, k + 1]
            cost += wx * (
                q_p * ((e[0] - rs[0]) ** 2 + (e[1] - rs[1]) ** 2)
                + 2.0 * q_th * (1.0 - ca.cos(e[2] - rs[2]))
                + q_v * (e[3] - vr1) ** 2
                + q_w * (e[4] - wr1) ** 2
            )
            cost += wk * r_tau * ca.sumsqr((U[:, k] - ca.vertcat(*ff)) / lim)
            cost += r_rate * ca.sumsqr((U[:, k] - prev) / lim)
            prev = U[:, k]
        self.n_w = N_STATE * (n + 1) + 2 * n
        self.n_g = N_STATE * (n + 1)
        nlp: dict[str, Any] = {
            "x": ca.vertcat(ca.vec(S), ca.vec(U)),
            "p": P,
            "f": cost,
            "g": ca.vertcat(*g),
        }
        self.solver = ca.nlpsol("nmpc", solver, nlp, _options(solver, max_iter, tol))
        self.lbx = [-math.inf] * (N_STATE * (n + 1)) + [-lim] * (2 * n)
        self.ubx = [math.inf] * (N_STATE * (n + 1)) + [lim] * (2 * n)

    def solve(self, w0: Any, lam_x: Any, lam_g: Any, param: Any) -> tuple[bool, Any, Any, Any, str]:
        """One solve: ``(success, w, lam_x, lam_g, status)``; never raises on a solver
        failure (a CasADi exception becomes ``success = False``)."""
        try:
            sol = self.solver(
                x0=w0, p=param, lbx=self.lbx, ubx=self.ubx, lbg=0.0, ubg=0.0,
                lam_x0=lam_x, lam_g0=lam_g,
            )  # fmt: skip
        except RuntimeError as exc:
            return False, None, None, None, f"{type(exc).__name__}: {exc}".splitlines()[0]
        stats = self.solver.stats()
        status = str(stats.get("return_status", ""))
        return (
            bool(stats.get("success", False)) or status in _CONVERGED,
            sol["x"],
            sol["lam_x"],
            sol["lam_g"],
            status,
        )


#: statuses that count as converged although the solver reports no success
_CONVERGED = ("Solved_To_Acceptable_Level",)


def _options(solver: str, max_iter: int, tol: float) -> dict[str, Any]:
    """IPOPT's options: silent, warm-started from the shifted previous solution."""
    if solver == "ipopt":
        return {
            "print_time": False,
            "ipopt.print_level": 0,
            "ipopt.sb": "yes",
            "ipopt.max_iter": max_iter,
            "ipopt.tol": tol,
            "ipopt.warm_start_init_point": "yes",
            # a warm start is near the optimum: start the barrier small and do not push the
            # iterate off the (torque) bounds (fewer iterations per step, the same solution)
            "ipopt.mu_init": 1e-5,
            "ipopt.warm_start_bound_push": 1e-9,
            "ipopt.warm_start_mult_bound_push": 1e-9,
            "error_on_fail": False,
        }
    raise ValueError(f"unknown NLP solver {solver!r}")


#: :class:`MPCProblem` of the same arguments, built once per process for a robot, grid and
#: options (the evaluator builds a fresh policy every episode: the symbolic set-up is not
#: repeated)
build_problem = lru_cache(maxsize=16)(MPCProblem)
