"""Torque-level nonlinear MPC on the nominal rigid model, nominal and offset-free.

Source
    J. B. Rawlings, D. Q. Mayne and M. M. Diehl (2017), *Model Predictive Control: Theory,
    Computation, and Design*, 2nd ed., Nob Hill: the tracking OCP (§1.2), multiple shooting and
    warm starts (§8.5, §8.8); G. Pannocchia and J. B. Rawlings (2003), "Disturbance models for
    offset-free model-predictive control", AIChE J. 49(2): 426-437 (the augmented disturbance
    model and its observer). Restated in ``docs/controllers.md`` §8.

Glossary
    ``s = (x, y, θ, v, ω)``   reduced rigid state; ``ŝ`` its measurement
    ``τ_k, τ_ff,k``           planned wheel torques and the nominal feed-forward along the
                              extrapolated reference [N m]
    ``d = (d_R, d_L)``        constant input-torque disturbance [N m]; ``d̂`` its estimate
    ``T, h``                  horizon and the MPC step after the first interval [s]
    ``γ``                     observer gain (per control period) [-]

Law (per control period, :mod:`baselines.nmpc_casadi` for the OCP)::

    (τ_0*, ..., τ_{N−1}*) = argmin OCP(ŝ, reference sample, τ_{−1}, d̂),   τ = τ_0*
    warm start: the previous solution shifted by dt (states interpolated, torques held)

``nmpc`` plans with ``d̂ = 0``. ``nmpc_offset_free`` (Pannocchia & Rawlings (2003), the input
disturbance model ``B_d = B``) augments the model with ``ḋ = 0`` and estimates ``d`` by a
Luenberger observer on the measured velocities::

    ν̂_k = RK4_dt(ŝ_{k−1}, τ_{k−1} + d̂)_ν                  (one-step prediction, applied torque)
    d̂ ← d̂ + γ B̄⁻¹ M̄ (ν_k − ν̂_k) / dt                      (innovation mapped to wheel torques)

``B̄⁻¹ M̄ Δν / dt`` inverts the one-step input sensitivity ``∂ν_{k}/∂d ≈ dt M̄⁻¹ B̄``, so the
estimation error shrinks by ``≈ (1 − γ)`` per period; with the disturbance in the model the
MPC's steady state has zero offset for a constant ``d`` (Pannocchia & Rawlings (2003),
Theorem 1). ``τ_{k−1}`` is the applied torque the measurement reports.

Failures. A solve that fails or does not converge in ``max_iter`` iterations never raises: the
row applies its previous plan shifted by one period (zero torque when it has none), counts it in
:attr:`NMPC.solver_failures` and warns once per episode.

Needs CasADi (``pip install 'nh-envs[mpc]'``); without it the baselines are registered (listed,
with the hint) and building one raises an ``ImportError`` saying what to install.
"""

from __future__ import annotations

import importlib.util
import math
import warnings
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from nh_envs.dynamics.plant import RigidPlant
from nh_envs.dynamics.rigid import wheel_torques
from nh_envs.validation import choice, integer, positive, real, real_fields

from .base import Baseline, register_baseline
from .measurement import read_measurement

__all__ = ["MPC_HINT", "casadi_available", "NMPCGains", "NMPC", "NMPCOffsetFree"]

#: what to install for the MPC baselines
MPC_HINT = "pip install 'nh-envs[mpc]'"
_SOLVERS = ("ipopt",)


def casadi_available() -> tuple[bool, str]:
    """``(available, note)``: whether CasADi can be imported here, else the install hint."""
    if importlib.util.find_spec("casadi") is None:
        return False, f"needs CasADi: {MPC_HINT}"
    return True, ""


def _casadi_side() -> Any:
    """:mod:`baselines.nmpc_casadi`, or an ``ImportError`` with the install hint."""
    ok, note = casadi_available()
    if not ok:
        raise ImportError(f"the MPC baselines {note}", name="casadi")
    from . import nmpc_casadi

    return nmpc_casadi


@dataclass(frozen=True, slots=True)
class NMPCGains:
    """Horizon, grid, weights and solver options of the OCP (``docs/controllers.md`` §8; all
    *chosen*, once, for every scenario)."""

    horizon: float = 0.5  # T, prediction horizon (>= 0.5 s: the floor) [s]
    step: float = 0.1  # h, MPC interval after the first (which is dt) [s]
    q_pos: float = 1e4  # q_p, position error weight [1/m²]
    q_heading: float = 1e2  # q_θ, heading weight [1/rad²]
    q_v: float = 10.0  # q_v, forward-speed weight [s²/m²]
    q_w: float = 1.0  # q_ω, yaw-rate weight [s²/rad²]
    r_tau: float = 1e-2  # r_τ, torque deviation from the feed-forward, per τ_max² [-]
    r_rate: float = 1e-1  # r_Δ, torque change between intervals, per τ_max² [-]
    terminal: float = 10.0  # multiplier of the last state stage [-]
    solver: str = "ipopt"  # the NLP solver (CasADi's IPOPT, warm-started)
    max_iter: int = 100  # solver iterations per control step (not converged: a failure)
    tol: float = 1e-6  # primal and dual tolerance of the solver
    observer_gain: float = 0.1  # γ of nmpc_offset_free's observer, in (0, 1] [-]

    def __post_init__(self) -> None:
        o = "NMPCGains"
        skip = ("solver", "max_iter", "q_heading", "q_v", "q_w", "r_tau", "r_rate")
        real_fields(self, positive_only=True, optional=False, skip=skip)
        for name in ("q_heading", "q_v", "q_w", "r_tau", "r_rate"):
            real(f"{o}.{name}", getattr(self, name), lo=0.0)
        real(f"{o}.horizon", self.horizon, lo=0.5, unit="s")
        positive(f"{o}.step", self.step, hi=self.horizon, unit="s")
        real(f"{o}.observer_gain", self.observer_gain, lo=0.0, lo_open=True, hi=1.0)
        choice(f"{o}.solver", self.solver, _SOLVERS)
        integer(f"{o}.max_iter", self.max_iter, lo=1, hi=10_000)

    def grid(self, dt: float) -> tuple[float, ...]:
        """``(dt, h, ..., h)`` covering the horizon (the first interval is the control
        period, so the first predicted step is the plant's step)."""
        n = max(1, math.ceil((self.horizon - dt) / self.step - 1e-9))
        return (float(dt),) + (float(self.step),) * n

    def weights(self) -> tuple[float, ...]:
        return (
            self.q_pos,
            self.q_heading,
            self.q_v,
            self.q_w,
            self.r_tau,
            self.r_rate,
            self.terminal,
        )


_FAILED = (
    "MPC solve failed or did not converge ({status}); applying the previous plan shifted by one "
    "period (zero torque without one)"
)


@register_baseline("nmpc")
class NMPC(Baseline):
    """Torque-level NMPC on the nominal rigid model (module docstring), CasADi + IPOPT.

    Model knowledge: the nominal robot (``M̄, C, F, B̄`` and the torque limit), as
    ``backstepping``; the reference over the horizon is extrapolated from the measured sample.
    Internal state per env: the last solution (warm start and fallback plan), its multipliers,
    the solver-failure count.
    """

    tasks = ("tracking",)
    Gains = NMPCGains
    #: ``(available, note)``: CasADi importable here, else the install hint (nh-envs list)
    availability = staticmethod(casadi_available)
    #: planned with a constant input-torque disturbance estimate (nmpc_offset_free)
    offset_free = False
    #: its row of the fairness table (nh_envs.bench.fairness): what it knows, what it cost
    fairness: ClassVar[dict[str, str]] = {
        "nominal_model": "full nominal rigid dynamics (the plant's own RK4 formula)",
        "measurement": "measurement (pose, ν, wheel speeds, reference)",
        "feedforward": "the reference over the 0.5 s horizon, extrapolated from its sample",
        "history": "the shifted previous plan (warm start)",
        "tuning": "weights and horizon chosen once (docs/controllers.md §8); no search",
        "tuned_on": "chosen once",
    }

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        cas = _casadi_side()
        g = self.gains
        self.n_sub = RigidPlant().n_substeps(self.nominal)
        self.problem = cas.build_problem(
            self.nominal, g.grid(self.dt), self.n_sub, g.weights(), g.solver, g.max_iter, g.tol
        )
        self._cas = cas
        self._shift = _shift_maps(self.problem.times, self.dt)
        #: per row: the solver's last status (diagnostics)
        self.last_status: list[str] = []

    # -- state ------------------------------------------------------------------------------
    def initial_state(self, n: int) -> dict[str, np.ndarray]:
        pr = self.problem
        return {
            "w": np.zeros((n, pr.n_w)),
            "lam_x": np.zeros((n, pr.n_w)),
            "lam_g": np.zeros((n, pr.n_g)),
            "has_plan": np.zeros(n),
            "failures": np.zeros(n),
            "warned": np.zeros(n),
            "d_hat": np.zeros((n, 2)),
            "s_prev": np.zeros((n, 5)),
            "has_prev": np.zeros(n),
        }

    @property
    def solver_failures(self) -> np.ndarray:
        """Per env row, the failed (or not converged) solves of this episode."""
        if self._state is None:
            return np.zeros(0, dtype=int)
        return self._state["failures"].astype(int)

    @property
    def disturbance_estimate(self) -> np.ndarray:
        """Per env row, ``d̂ = (d_R, d_L)`` [N m] (zero for ``nmpc``)."""
        if self._state is None:
            return np.zeros((0, 2))
        return self._state["d_hat"].copy()

    # -- the law ----------------------------------------------------------------------------
    def act(self, obs: np.ndarray, st: dict[str, np.ndarray]) -> np.ndarray:
        z = read_measurement(self, obs)
        n = obs.shape[0]
        cols = [np.atleast_1d(np.asarray(c, dtype=float)) for c in z]
        t, x, y, th, v, w = cols[:6]
        xr, yr, thr, vr, wr, dvr, dwr = cols[8:15]
        ddwr = self.col(obs, "ref_ddomega")
        applied = np.stack([self.col(obs, "torque_R"), self.col(obs, "torque_L")], axis=1)
        s_now = np.stack([x, y, th, v, w], axis=1)
        if self.offset_free:
            self._observe(st, s_now, applied)
        out = np.zeros((n, 2))
        self.last_status = [""] * n
        for i in range(n):
            ref = (xr[i], yr[i], thr[i], vr[i], wr[i], dvr[i], dwr[i], ddwr[i])
            out[i] = self._solve_row(i, st, s_now[i], ref, applied[i])
        st["s_prev"] = s_now
        st["has_prev"] = np.ones(n)
        return out

    def _solve_row(
        self, i: int, st: dict[str, np.ndarray], s: np.ndarray, ref: tuple[float, ...], u_prev: Any
    ) -> np.ndarray:
        pr = self.problem
        ns = 5 * (pr.n + 1)
        if st["has_plan"][i]:
            w0 = self._shifted(st["w"][i])
            # the measured θ is wrapped to (−π, π]: move the planned headings by the multiple of
            # 2π nearest to it, or the warm start would ask for a full turn at each wrap
            turns = np.round((w0[2] - s[2]) / (2.0 * math.pi))
            w0[2:ns:5] -= turns * 2.0 * math.pi
        else:  # a cold start: the state held, the torques at zero
            w0 = np.zeros(pr.n_w)
            w0[:ns] = np.tile(s, pr.n + 1)
        w0[:5] = s
        param = np.concatenate([s, ref, u_prev, st["d_hat"][i]])
        ok, sol, lam_x, lam_g, status = pr.solve(w0, st["lam_x"][i], st["lam_g"][i], param)
        self.last_status[i] = status
        if ok:
            wi = np.asarray(sol, dtype=float).reshape(-1)
            if np.all(np.isfinite(wi)):
                st["w"][i] = wi
                st["lam_x"][i] = np.asarray(lam_x, dtype=float).reshape(-1)
                st["lam_g"][i] = np.asarray(lam_g, dtype=float).reshape(-1)
                st["has_plan"][i] = 1.0
                return wi[ns : ns + 2]
        # failure: the previous plan shifted by one period, or zero torque
        st["failures"][i] += 1.0
        if not st["warned"][i]:
            st["warned"][i] = 1.0
            warnings.warn(
                f"baseline {self.name!r}: env row {i}: "
                + _FAILED.format(status=status or "?")
                + " (warned once per episode)",
                RuntimeWarning,
                stacklevel=4,
            )
        if not st["has_plan"][i]:
            return np.zeros(2)
        st["w"][i] = w0
        st["lam_x"][i] = 0.0
        st["lam_g"][i] = 0.0
        return w0[ns : ns + 2].copy()

    def _shifted(self, w: np.ndarray) -> np.ndarray:
        """The solution ``w`` shifted by one control period (states interpolated linearly in
        time, torques of the interval that contains the shifted time; the end held)."""
        pr = self.problem
        ns = 5 * (pr.n + 1)
        a, idx = self._shift
        states = w[:ns].reshape(pr.n + 1, 5)
        torques = w[ns:].reshape(pr.n, 2)
        return np.concatenate([(a @ states).reshape(-1), torques[idx].reshape(-1)])

    def _observe(self, st: dict[str, np.ndarray], s_now: np.ndarray, applied: np.ndarray) -> None:
        """The Luenberger update of ``d̂`` (module docstring) on the rows with a previous step."""
        p, dt, gain = self.nominal, self.dt, self.gains.observer_gain
        for i in np.flatnonzero(st["has_prev"]):
            tau = applied[i] + st["d_hat"][i]
            pred = self._cas.model_step(
                tuple(st["s_prev"][i]), tau[0], tau[1], p, dt, self.n_sub, math
            )
            dv, dw = s_now[i, 3] - pred[3], s_now[i, 4] - pred[4]
            d_r, d_l = wheel_torques(p.mass_eff * dv / dt, p.inertia_eff * dw / dt, p)
            lim = p.torque_limit
            st["d_hat"][i] = np.clip(st["d_hat"][i] + gain * np.array([d_r, d_l]), -lim, lim)


def _shift_maps(times: tuple[float, ...], dt: float) -> tuple[np.ndarray, np.ndarray]:
    """``(A, idx)``: new states ``A @ S`` (linear interpolation at ``t_k + dt``, held past the
    end) and new torques ``U[idx]`` (the interval containing ``t_k + dt``)."""
    t = np.asarray(times)
    n = len(t) - 1
    a = np.zeros((n + 1, n + 1))
    for k in range(n + 1):
        tk = min(t[k] + dt, t[-1])
        j = min(int(np.searchsorted(t, tk, side="right")) - 1, n - 1)
        lam = (tk - t[j]) / (t[j + 1] - t[j])
        a[k, j], a[k, j + 1] = 1.0 - lam, lam
    starts = np.minimum(t[:-1] + dt, t[-1] - 1e-12)
    idx = np.minimum(np.searchsorted(t, starts, side="right") - 1, n - 1)
    return a, idx


@register_baseline("nmpc_offset_free")
class NMPCOffsetFree(NMPC):
    """:class:`NMPC` on the model augmented with a constant input-torque disturbance, estimated
    online by a Luenberger observer (Pannocchia & Rawlings (2003); module docstring)."""

    offset_free = True
    fairness: ClassVar[dict[str, str]] = {
        **NMPC.fairness,
        "nominal_model": "full nominal rigid dynamics + a constant input-torque disturbance",
        "history": "the shifted previous plan, the observer's disturbance estimate",
    }
