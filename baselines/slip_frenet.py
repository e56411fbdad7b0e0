"""Slip-aware Serret–Frenet path following on the slow manifold (LAJD 2021).

Source
    LAJD (2021), "Trajectory tracking control of wheeled autonomous vehicles with slipping: an
    oriented-manifold approach", Latin American Journal of Development 3(6): §2.1 (curvilinear
    model), §3 (kinematic and dynamic controller), §4 (barrier ``E2``, gains, the P3-DX
    lemniscate). Its kinematic law (eqs. (13)-(16)) and part of its model are lost in the
    extraction; ``docs/controllers.md`` §6 restates the *method*, and the concrete law below is
    *derived here* from it.

Glossary
    ``p = P0 + l (cos θ, sin θ)``  look-ahead point, ``l`` = the nominal robot's ``lookahead`` [m]
    ``(s, d, α)``             Frenet coordinates of P0 (the measurement's ``path_s, path_d,
                              path_alpha``): arclength, signed lateral distance (left > 0),
                              heading relative to the path tangent
    ``(s_p, d_p, α_p)``       the same for ``p``; ``κ, κ'`` curvature and ``dκ/ds`` [1/m, 1/m²]
    ``(u, w, ω)``             forward and lateral velocity of P0 and yaw rate [m/s, m/s, rad/s]
    ``µ̄ = (w̄, s̄R, s̄L)``       quasi-steady slip on the slow manifold (``docs/models.md``;
                              :func:`nh_envs.dynamics.flexible.slow_manifold_slip`) [m/s]
    ``E2``                    barrier transform of ``d_p`` (LAJD (2021), §4), ``|d_p| < d0``
    ``v*``                    desired speed (``ref_v``), ``v̇*`` its rate (``ref_dv``)
    ``ε``                     the flexibility the controller *assumes* (gain ``epsilon``);
                              ``epsilon = 0`` is its "ε = 0 twin" (no slip compensation)
    ``k1, k2, δ1``            LAJD (2021), §4 gains (speed, lateral, regulariser); ``k_ω``,
                              ``d0`` chosen

Look-ahead Frenet kinematics (*derived*; :func:`lookahead_frenet_rates`). In the body frame the
velocity of ``p`` is ``(u, w + l ω)``, so the Serret–Frenet equations of P0 with lateral slip
(``docs/models.md``, "Flexible model"; :func:`nh_envs.dynamics.flexible.frenet_rates`) hold for
``p`` with ``w → w + l ω``::

    ṡ_p = (u cos α_p − (w + l ω) sin α_p) / (1 − κ d_p)
    ḋ_p =  u sin α_p + (w + l ω) cos α_p
    α̇_p =  ω − κ ṡ_p

(the paper's vector fields ``g1..g3`` have the same structure; tested against finite differences of
a simulated trajectory.) ``(s_p, d_p, α_p, κ_p)`` are obtained from the measured P0 coordinates
through the osculating circle at the foot point, corrected for ``κ'``
(:func:`lookahead_coordinates`; exact on lines and circles).

Velocity estimate (wheel encoders, as on the P3-DX). Odometry ``v_o = r(ΩR + ΩL)/2``,
``ω_o = r(ΩR − ΩL)/(2b)`` is biased by the longitudinal slip; the slow manifold predicts it
(``u + bω = rΩR + sR``, ``u − bω = rΩL + sL``)::

    µ̄ = slow_manifold_slip(v_o, ω_o, τ_applied; ε)
    v̂ = v_o + (s̄R + s̄L)/2,     ω̂ = ω_o + (s̄R − s̄L)/(2b)      (longitudinal slip compensated)

Kinematic layer (makes ``E2 → 0`` at rate ``k2``, ``v → v*`` at rate ``k1``; ``α_p`` follows its
stable zero dynamics ``α̇_p = −(v/l) tan α_p`` on straight segments, so ``α → 0`` there and
``α_p → asin(l κ)`` on arcs)::

    E2 = (2 d0/π) tan(π d_p / (2 d0))                                 (LAJD (2021), §4)
    ḋ_des = −k2 E2 cos²(π d_p / (2 d0))                  (so that Ė2 = −k2 E2)
    ω_c = [ḋ_des − v̂ sin α_p − w̄ cos α_p] / (l c_δ(α_p)),   c_δ = max(cos α_p, δ1)

The ``w̄ cos α_p`` term is the lateral slip compensation: ``v̂ sin α + w̄ cos α = V sin(α + β)``
with the drift angle ``β = atan(w̄ / v̂)``, i.e. the drift angle added to the heading error
(``docs/controllers.md`` §6). ``δ1`` keeps the inversion finite at ``α_p = ±π/2`` and makes driving
the path backwards (``|α_p| > π/2``) unstable: there ``ω_c ≈ −v̂ sin α_p/(l δ1)`` turns the robot
towards ``α_p = 0``.

Dynamic layer (inverse dynamics of the rigid, ε = 0, model with the nominal robot)::

    v̇_des = v̇* − k1 (v̂ − v*),     ω̇_des = ω̇_c + k_ω (ω_c − ω̂)    (ω̇_c: backward difference)
    τ = B̄⁻¹ [M̄ ν̇_des + C(ν̂) ν̂ + F(ν̂)]        (:func:`nh_envs.dynamics.rigid.inverse_dynamics`)

Chosen values (the paper does not give them): ``d0 = 0.5 m`` (above the start offsets of the path
tasks, well inside the curvature radius of the preset's lemniscate), ``k_ω = 10 1/s`` (the
velocity loop ten times faster than the kinematic one). The controller never reads the
plant's published slip (privileged) nor the published ``v, ω`` (true body velocities on the
flexible plant): only the pose-derived path data, the wheel encoders and the applied torque.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from nh_envs.dynamics.flexible import FlexibleParams, frenet_rates, slow_manifold_slip
from nh_envs.dynamics.inputs import Inputs
from nh_envs.dynamics.rigid import body_velocity, inverse_dynamics
from nh_envs.validation import nonneg, real, real_fields

from .base import Baseline, register_baseline

__all__ = [
    "SlipFrenetGains",
    "lookahead_coordinates",
    "lookahead_frenet_rates",
    "barrier",
    "odometry_with_slip",
    "slip_frenet_law",
    "SlipFrenet",
]


@dataclass(frozen=True, slots=True)
class SlipFrenetGains:
    """LAJD (2021), §4 gains (``k1 = k2 = 1``, ``δ1 = 0.01``), the assumed ``ε`` and the chosen
    values (module docstring)."""

    k1: float = 1.0  # speed-error gain [1/s] (§4)
    k2: float = 1.0  # lateral (barrier E2) gain [1/s] (§4)
    delta1: float = 0.01  # δ1, regulariser of cos α_p [-] (§4)
    d0: float = 0.5  # barrier half-width [m] (chosen, module docstring)
    k_omega: float = 10.0  # yaw-rate loop gain of the dynamic layer [1/s] (chosen)
    rate_filter: float = 0.1  # time constant T_f of the ω̇_c low-pass [s] (chosen)
    epsilon: float = 3e-5  # ε assumed by the slip compensation [1/N · N]; 0: the ε = 0 twin

    def __post_init__(self) -> None:
        o = "SlipFrenetGains"
        real_fields(self, positive_only=True, optional=False, skip=("delta1", "epsilon"))
        # δ1 is a floor of cos α_p: in (0, 1)
        real(f"{o}.delta1", self.delta1, lo=0.0, lo_open=True, hi=1.0, hi_open=True)
        eps = nonneg(f"{o}.epsilon", self.epsilon)
        if eps != 0.0:  # the plant's own range of ε (0 is the ε = 0 twin: no slip model)
            try:
                FlexibleParams(epsilon=eps)
            except ValueError as exc:
                raise ValueError(f"{o}.epsilon (the assumed ε): {exc}") from None


def lookahead_coordinates(
    d: Any, alpha: Any, kappa: Any, dkappa: Any, l: float
) -> tuple[Any, Any, Any, Any]:
    """``(Δs, d_p, α_p, κ_p)`` of the look-ahead point from P0's Frenet data (*derived*).

    In the Frenet frame of P0's foot point, ``p = (l cos α, d + l sin α)``; it is projected on
    the osculating circle (curvature ``κ``, centre ``(0, 1/κ)``)::

        φ = atan2(κ p_x, 1 − κ p_y),   Δs = φ/κ (→ p_x as κ → 0),   α_p = α − φ
        d_p = (2 p_y − κ (p_x² + p_y²)) / (1 + sqrt((κ p_x)² + (1 − κ p_y)²))
        κ_p = κ + κ' Δs

    then corrected for the curvature rate, ``d_p −= κ' Δs³/6``, ``α_p −= κ' Δs²/2``. Exact on
    straight lines and circles (tested; within 0.2 mm on the preset's figure-eight at l = 0.2 m).
    """
    px = l * np.cos(alpha)
    py = d + l * np.sin(alpha)
    kx, ky = kappa * px, 1.0 - kappa * py
    phi = np.arctan2(kx, ky)
    small = np.abs(kappa) < 1e-9
    ds = np.where(small, px, phi / np.where(small, 1.0, kappa))
    d_p = (2.0 * py - kappa * (px * px + py * py)) / (1.0 + np.sqrt(kx * kx + ky * ky))
    # curvature-rate correction: the path leaves its osculating circle by κ' Δs³/6 (its
    # tangent by κ' Δs²/2)
    ds2 = ds * ds
    return ds, d_p - dkappa * ds2 * ds / 6.0, alpha - phi - 0.5 * dkappa * ds2, kappa + dkappa * ds


def lookahead_frenet_rates(
    u: Any, w: Any, omega: Any, alpha_p: Any, d_p: Any, kappa_p: Any, l: float
) -> tuple[Any, Any, Any]:
    """``(ṡ_p, ḋ_p, α̇_p)`` of the look-ahead point (module docstring): P0's Serret–Frenet
    rates (:func:`nh_envs.dynamics.flexible.frenet_rates`) with the lateral velocity of p,
    ``w + l ω``."""
    return frenet_rates(u, w + l * omega, omega, alpha_p, d_p, kappa_p, np)


def barrier(d: Any, d0: float) -> tuple[Any, Any]:
    """``(E2, c)`` with ``E2 = (2 d0/π) tan(π d/(2 d0))`` (LAJD (2021), §4) and
    ``c = cos(π d/(2 d0))``, so that ``∂E2/∂d = 1/c²``. ``d`` is clipped to ``±0.999 d0`` (the
    paper's "pre-controlling stage" is not modelled: beyond ``d0`` the barrier saturates)."""
    a = 0.5 * math.pi * np.clip(d, -0.999 * d0, 0.999 * d0) / d0
    return (2.0 * d0 / math.pi) * np.tan(a), np.cos(a)


def odometry_with_slip(
    om_r: Any, om_l: Any, tau_r: Any, tau_l: Any, p: Any, epsilon: float
) -> tuple[Any, Any, Any]:
    """``(v̂, ω̂, w̄)``: encoder odometry corrected by the slow-manifold slip (module docstring).

    With ``epsilon = 0`` it is plain odometry and ``w̄ = 0``.
    """
    v_o, w_o = body_velocity(om_r, om_l, p)
    if epsilon == 0.0:
        return v_o, w_o, 0.0 * v_o
    fp = FlexibleParams(epsilon=float(epsilon))
    w_bar, s_r, s_l = slow_manifold_slip(v_o, w_o, Inputs(tau_r, tau_l), p, fp, np)
    return v_o + 0.5 * (s_r + s_l), w_o + 0.5 * (s_r - s_l) / p.half_track, w_bar


def slip_frenet_law(
    d: Any,
    alpha: Any,
    kappa: Any,
    dkappa: Any,
    v_star: Any,
    dv_star: Any,
    om_r: Any,
    om_l: Any,
    tau_r: Any,
    tau_l: Any,
    w_c_prev: Any,
    dw_c_prev: Any,
    dt: Any,
    g: SlipFrenetGains,
    p: Any,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Torques ``(n, 2)`` [N m], the yaw-rate command ``ω_c`` and its filtered rate ``ω̇_c``
    (``(n,)`` each; module docstring).

    ``w_c_prev, dw_c_prev`` are the previous ``ω_c`` (NaN where there is none: no feed-forward
    then) and filtered rate; ``dt`` the time since they were computed (one control period, or
    ``(n,)`` periods after held measurements, :mod:`baselines.base`).
    """
    l = p.lookahead
    v, w, w_bar = odometry_with_slip(om_r, om_l, tau_r, tau_l, p, g.epsilon)
    _, d_p, a_p, _ = lookahead_coordinates(d, alpha, kappa, dkappa, l)
    e2, c_half = barrier(d_p, g.d0)
    dd_des = -g.k2 * e2 * c_half * c_half  # Ė2 = (∂E2/∂d) ḋ = −k2 E2
    ca = np.cos(a_p)
    c_reg = np.maximum(ca, g.delta1)
    w_c = (dd_des - v * np.sin(a_p) - w_bar * ca) / (l * c_reg)
    fd = np.where(np.isfinite(w_c_prev), (w_c - np.nan_to_num(w_c_prev)) / dt, 0.0)
    dw_c = dw_c_prev + dt / (g.rate_filter + dt) * (fd - dw_c_prev)
    vd = dv_star - g.k1 * (v - v_star)
    wd = dw_c + g.k_omega * (w_c - w)
    # slow-manifold correction of the surge equation, m (u̇ − ω w) = ΣF^x (docs/models.md,
    # "Flexible model")
    vd_eff = vd - p.mass / p.mass_eff * w * w_bar
    tau_r_new, tau_l_new = inverse_dynamics(v, w, vd_eff, wd, p, m=np)
    return np.stack([tau_r_new, tau_l_new], axis=-1), w_c, dw_c


@register_baseline("slip_frenet")
class SlipFrenet(Baseline):
    """LAJD (2021): Serret–Frenet look-ahead path following, rigid inverse dynamics,
    slow-manifold slip compensation for the assumed ``epsilon`` (``epsilon=0``: the ε = 0 twin).

    Runs the ``path_following`` task only (it reads ``path_d, path_alpha, path_kappa,
    path_dkappa``). Internal state per env: the previous yaw-rate command.
    """

    tasks = ("path_following",)
    Gains = SlipFrenetGains

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        if not self.nominal.lookahead > 0:
            raise ValueError(
                f"baseline 'slip_frenet' needs a robot with lookahead > 0 (the look-ahead point "
                f"of LAJD 2021), got lookahead={self.nominal.lookahead!r}; use pioneer_p3dx "
                "(l = 0.2 m) or robot.replace(lookahead=...)"
            )

    def initial_state(self, n: int) -> dict[str, np.ndarray]:
        return {"w_c": np.full(n, np.nan), "dw_c": np.zeros(n)}

    def act(self, obs: np.ndarray, st: dict[str, np.ndarray]) -> np.ndarray:
        col = self.col
        tau, st["w_c"], st["dw_c"] = slip_frenet_law(
            col(obs, "path_d"),
            col(obs, "path_alpha"),
            col(obs, "path_kappa"),
            col(obs, "path_dkappa"),
            col(obs, "ref_v"),
            col(obs, "ref_dv"),
            col(obs, "wheel_speed_R"),
            col(obs, "wheel_speed_L"),
            col(obs, "torque_R"),
            col(obs, "torque_L"),
            st["w_c"],
            st["dw_c"],
            self.dt if np.all(self.periods == 1.0) else self.dt * self.periods,
            self.gains,
            self.nominal,
        )
        return tau
