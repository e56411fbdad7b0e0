"""Test oracles: ``scipy.integrate.solve_ivp(method="Radau")`` on the plants' own right-hand
sides, with the torque held over each control period (zero-order hold).

The references of the accuracy tests (``tests/test_rigid.py``, ``tests/test_flexible.py``) and
of ``benchmarks/bench_flexible.py`` (which puts ``tests/`` on ``sys.path`` to import this
module). scipy is a test dependency only: nothing in ``nh_envs`` imports it.

One robot per call: ``state0 (D,)``, ``torques (K, 2)`` (saturated here, as the plants do) and
``disturbances (K, 2)`` (zero if None) applied over successive intervals of ``dt``. The
integrator restarts at each interval, so the input jumps are resolved exactly. Each oracle
returns the states at the ``K + 1`` sample times ``(K + 1, D)`` and the number of right-hand
side evaluations.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
from scipy.integrate import solve_ivp

from nh_envs.dynamics import rigid
from nh_envs.dynamics.flexible import STATE_DIM, FlexibleParams, derivatives
from nh_envs.dynamics.inputs import Inputs

__all__ = ["rigid_reference_solution", "flexible_reference_solution"]


def _zoh_radau(
    fun: Callable[[np.ndarray, Inputs], Any],
    jac: Callable[[np.ndarray, Inputs], np.ndarray] | None,
    state0: np.ndarray,
    torques: np.ndarray,
    p: Any,
    dt: float,
    disturbances: np.ndarray | None,
    rtol: float,
    atol: float,
) -> tuple[np.ndarray, int]:
    """Radau over each interval of ``dt`` with ``(τR, τL, d_v, d_ω)`` held (module docstring).
    ``fun(z, inputs)`` is the right-hand side, ``jac(z, inputs)`` its Jacobian or None (then
    Radau's own finite differences)."""
    tau = rigid.saturate(np.asarray(torques, dtype=float), p)
    dist = np.zeros_like(tau) if disturbances is None else np.asarray(disturbances, dtype=float)
    s = np.asarray(state0, dtype=float).copy()
    out = [s.copy()]
    nfev = 0
    for k in range(tau.shape[0]):
        args = Inputs(float(tau[k, 0]), float(tau[k, 1]), float(dist[k, 0]), float(dist[k, 1]))
        kw: dict[str, Any] = {}
        if jac is not None:
            kw["jac"] = lambda _t, z, args=args: jac(z, args)
        sol = solve_ivp(
            lambda _t, z, args=args: fun(z, args),
            (0.0, dt),
            s,
            method="Radau",
            rtol=rtol,
            atol=atol,
            **kw,
        )
        if not sol.success:
            raise RuntimeError(f"solve_ivp failed in interval {k}: {sol.message}")
        nfev += int(sol.nfev) + int(sol.njev) * (s.size + 1)
        s = sol.y[:, -1].copy()
        out.append(s.copy())
    return np.array(out), nfev


def rigid_reference_solution(
    state0: np.ndarray,
    torques: np.ndarray,
    p: Any,
    dt: float,
    disturbances: np.ndarray | None = None,
    rtol: float = 1e-10,
    atol: float = 1e-12,
) -> tuple[np.ndarray, int]:
    """Radau on :func:`nh_envs.dynamics.rigid.derivatives` (state ``(7,)``)."""

    def fun(z: np.ndarray, args: Inputs) -> Any:
        return rigid.derivatives(z, args, p, np)

    return _zoh_radau(fun, None, state0, torques, p, dt, disturbances, rtol, atol)


def flexible_reference_solution(
    state0: np.ndarray,
    torques: np.ndarray,
    p: Any,
    fp: FlexibleParams,
    dt: float,
    disturbances: np.ndarray | None = None,
    rtol: float = 1e-9,
    atol: float = 1e-10,
) -> tuple[np.ndarray, int]:
    """Radau on :func:`nh_envs.dynamics.flexible.derivatives` (state ``(10,)``, ε > 0). The
    Jacobian is by finite differences, one vectorised call (counted in the evaluations)."""

    def fun(z: np.ndarray, args: Inputs) -> list[float]:
        return list(derivatives([float(c) for c in z], args, p, fp, math))

    def jac(z: np.ndarray, args: Inputs) -> np.ndarray:
        hs = 1e-7 * np.maximum(np.abs(z), 1e-3)
        zz = z[:, None] + np.diag(hs)
        zz = np.concatenate([z[:, None], zz], axis=1)
        f = np.array(derivatives(zz, args, p, fp, np))
        return (f[:, 1:] - f[:, :1]) / hs

    assert np.asarray(state0).shape == (STATE_DIM,)
    return _zoh_radau(fun, jac, state0, torques, p, dt, disturbances, rtol, atol)
