"""Extended Kalman filter for odometry calibration: pose and wheel geometry ``[x, y, θ, r, b]``.

Source
    X. Lang, "A trajectory tracking controller design for a nonholonomic mobile robot", 2013,
    "Parameter Estimation"; restated in docs/controllers.md, "5. Extended-Kalman-filter
    calibration".

Glossary
    ``X = [x, y, θ, r, b]``  filter state: pose of the axle midpoint [m, m, rad], wheel radius
                             ``r`` [m] and half track ``b`` [m]; ``ṙ = ḃ = 0`` (Lang (2013))
    ``P``                    5×5 state covariance
    ``Ω = (ΩR, ΩL)``         measured wheel spin rates [rad/s]: the filter's *input*
    ``S, D``                 ``(ΩR + ΩL)/2`` and ``(ΩR − ΩL)/2`` [rad/s]
    ``v = r S, ω = r D / b`` body velocities implied by the state [m/s, rad/s]
    ``z = (x, y, θ)``        measured pose: the filter's *measurement* (``H = [I₃ 0]``)
    ``Q, R``                 process and measurement noise covariances (:class:`EKFNoise`)

Model (Lang (2013): ``ẋ = r S cos θ``, ``ẏ = r S sin θ``, ``θ̇ = r D / b``, ``ṙ = ḃ = 0``), discretised
over one control period ``h`` with the wheel speeds averaged over the period (trapezoid) and
the heading at the midpoint (second order, *derived*)::

    θm = θ + ω h / 2
    x⁺ = x + v h cos θm,   y⁺ = y + v h sin θm,   θ⁺ = θ + ω h,   r⁺ = r,   b⁺ = b

Predict ``X⁺ = f(X, Ω)``, ``P⁺ = F P Fᵀ + G Σ_Ω Gᵀ + Q_w h`` with the Jacobians
``F = ∂f/∂X`` and ``G = ∂f/∂Ω`` in closed form (:func:`ekf_predict`; tested against finite
differences). Update with the pose: innovation ``z − HX`` (heading wrapped to (−π, π]),
``K = P Hᵀ (H P Hᵀ + R)⁻¹``, Joseph-form covariance (:func:`ekf_update`).

Noise covariances (:class:`EKFNoise`, documented defaults; Lang (2013) takes Q = R = I "for simplicity",
which is not dimensionally meaningful here):

* ``R = diag(σ_x², σ_y², σ_θ²)``, ``σ_pose = (0.01 m, 0.01 m, 0.01 rad)``: a motion-capture or
  laser-localisation pose, an order above the env's noise levels used in the tests;
* ``Σ_Ω = σ_Ω² I``, ``σ_Ω = 0.05 rad/s``: encoder-rate noise, mapped through ``G``;
* ``Q_w = diag(q_xy², q_xy², q_θ², q_r², q_b²)`` per second: ``q_xy = 1e-3 m/√s`` and
  ``q_θ = 1e-3 rad/√s`` for unmodelled motion (small slip, discretisation); ``q_r = q_b = 0``
  (Lang (2013): constant parameters);
* prior ``P0 = diag(σ_x², σ_y², σ_θ², (ρ r₀)², (ρ b₀)²)`` with ``ρ = 0.2``: the nominal
  geometry is trusted to 20 % (the mismatch scenarios are 10-20 %).

Observability: ``r`` is seen through the distance travelled per wheel turn (``S ≠ 0``), ``r/b``
through the heading change (``D ≠ 0``); Lang (2013) drives ``Ω = (4, 2) rad/s`` so that both hold.
Every function is batched over envs: ``X`` is ``(n, 5)``, ``P`` is ``(n, 5, 5)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from nh_envs.sim.tasks import wrap_angle

__all__ = [
    "EKFNoise",
    "ekf_initial",
    "ekf_motion",
    "ekf_predict",
    "ekf_update",
    "OdometryEKF",
]


@dataclass(frozen=True, slots=True)
class EKFNoise:
    """Noise levels of the calibration EKF (module docstring: the defaults and their reasons)."""

    sigma_pose: tuple[float, float, float] = (0.01, 0.01, 0.01)  # σ of measured x, y [m], θ [rad]
    sigma_wheel: float = 0.05  # σ_Ω of each measured wheel speed [rad/s]
    q_xy: float = 1e-3  # random-walk density of x, y [m/√s]
    q_theta: float = 1e-3  # random-walk density of θ [rad/√s]
    q_r: float = 0.0  # random-walk density of r [m/√s] (Lang (2013): r constant)
    q_b: float = 0.0  # random-walk density of b [m/√s] (Lang (2013): b constant)
    prior_rel: float = 0.2  # ρ: prior σ of r, b relative to their initial values [-]

    def __post_init__(self) -> None:
        sp = tuple(float(s) for s in self.sigma_pose)
        if len(sp) != 3 or not all(math.isfinite(s) and s > 0 for s in sp):
            raise ValueError(
                f"EKFNoise.sigma_pose must be three numbers > 0, got {self.sigma_pose!r}"
            )
        object.__setattr__(self, "sigma_pose", sp)
        for name in ("sigma_wheel", "q_xy", "q_theta", "q_r", "q_b"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ValueError(f"EKFNoise.{name} must be a finite number >= 0, got {v!r}")
        if not (
            isinstance(self.prior_rel, (int, float))
            and math.isfinite(self.prior_rel)
            and self.prior_rel > 0
        ):
            raise ValueError(
                f"EKFNoise.prior_rel must be a finite number > 0, got {self.prior_rel!r}"
            )

    def measurement_cov(self) -> np.ndarray:
        """``R`` (3×3)."""
        return np.diag(np.square(self.sigma_pose))


def ekf_initial(
    pose: np.ndarray, r0: Any, b0: Any, noise: EKFNoise
) -> tuple[np.ndarray, np.ndarray]:
    """``(X, P)`` for ``n`` envs from poses ``(n, 3)`` and the initial geometry ``r0, b0``."""
    pose = np.atleast_2d(np.asarray(pose, dtype=float))
    n = pose.shape[0]
    r0 = np.broadcast_to(np.asarray(r0, dtype=float), (n,))
    b0 = np.broadcast_to(np.asarray(b0, dtype=float), (n,))
    x = np.column_stack([pose, r0, b0])
    sp = noise.sigma_pose
    diag = np.column_stack([
        np.full(n, sp[0] ** 2), np.full(n, sp[1] ** 2), np.full(n, sp[2] ** 2),
        (noise.prior_rel * r0) ** 2, (noise.prior_rel * b0) ** 2,
    ])  # fmt: skip
    p = np.zeros((n, 5, 5))
    idx = np.arange(5)
    p[:, idx, idx] = diag
    return x, p


def ekf_motion(
    x: np.ndarray, om_r: np.ndarray, om_l: np.ndarray, h: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(f(X, Ω), F = ∂f/∂X, G = ∂f/∂Ω)``: the discretised model of the module docstring.

    ``x`` is ``(n, 5)``, ``om_r, om_l`` are ``(n,)``; returns ``(n, 5)``, ``(n, 5, 5)``,
    ``(n, 5, 2)``.
    """
    th, r, b = x[:, 2], x[:, 3], x[:, 4]
    s = 0.5 * (om_r + om_l)
    d = 0.5 * (om_r - om_l)
    v = r * s
    w = r * d / b
    thm = th + 0.5 * w * h
    c, sn = np.cos(thm), np.sin(thm)
    out = np.column_stack([x[:, 0] + v * h * c, x[:, 1] + v * h * sn, th + w * h, r, b])
    n = x.shape[0]
    f = np.zeros((n, 5, 5))
    f[:, [0, 1, 2, 3, 4], [0, 1, 2, 3, 4]] = 1.0
    dthm_dr = 0.5 * h * d / b
    dthm_db = -0.5 * h * r * d / (b * b)
    vh = v * h
    f[:, 0, 2] = -vh * sn
    f[:, 0, 3] = s * h * c - vh * sn * dthm_dr
    f[:, 0, 4] = -vh * sn * dthm_db
    f[:, 1, 2] = vh * c
    f[:, 1, 3] = s * h * sn + vh * c * dthm_dr
    f[:, 1, 4] = vh * c * dthm_db
    f[:, 2, 3] = h * d / b
    f[:, 2, 4] = -h * r * d / (b * b)
    g = np.zeros((n, 5, 2))
    dv = 0.5 * r  # ∂v/∂Ω_i
    for j, sign in ((0, 1.0), (1, -1.0)):
        dw = sign * 0.5 * r / b  # ∂ω/∂Ω_i
        g[:, 0, j] = h * (dv * c - v * sn * 0.5 * h * dw)
        g[:, 1, j] = h * (dv * sn + v * c * 0.5 * h * dw)
        g[:, 2, j] = h * dw
    return out, f, g


def ekf_predict(
    x: np.ndarray, p: np.ndarray, om_r: np.ndarray, om_l: np.ndarray, h: float, noise: EKFNoise
) -> tuple[np.ndarray, np.ndarray]:
    """Time update over ``h`` [s] with the (period-averaged) measured wheel speeds."""
    xn, f, g = ekf_motion(x, om_r, om_l, h)
    qw = np.array([noise.q_xy, noise.q_xy, noise.q_theta, noise.q_r, noise.q_b]) ** 2 * h
    pn = f @ p @ np.swapaxes(f, 1, 2) + noise.sigma_wheel**2 * (g @ np.swapaxes(g, 1, 2))
    pn = pn + np.diag(qw)[None]
    return xn, 0.5 * (pn + np.swapaxes(pn, 1, 2))


def ekf_update(
    x: np.ndarray, p: np.ndarray, z: np.ndarray, noise: EKFNoise
) -> tuple[np.ndarray, np.ndarray]:
    """Measurement update with the measured pose ``z`` ``(n, 3)`` (heading innovation wrapped)."""
    r = noise.measurement_cov()
    innov = np.asarray(z, dtype=float) - x[:, :3]
    innov[:, 2] = wrap_angle(innov[:, 2], np)
    s = p[:, :3, :3] + r[None]
    k = np.linalg.solve(s, p[:, :3, :]).transpose(0, 2, 1)  # P Hᵀ S⁻¹ (S, P symmetric)
    xn = x + np.einsum("nij,nj->ni", k, innov)
    xn[:, 2] = wrap_angle(xn[:, 2], np)
    ikh = np.broadcast_to(np.eye(5), p.shape).copy()
    ikh[:, :, :3] -= k
    pn = ikh @ p @ np.swapaxes(ikh, 1, 2) + k @ r[None] @ np.swapaxes(k, 1, 2)
    return xn, 0.5 * (pn + np.swapaxes(pn, 1, 2))


class OdometryEKF:
    """Convenience wrapper: the filter for ``n`` envs, stepped once per control period.

    ``step(pose, om_r, om_l)`` predicts with the wheel speeds averaged between the previous
    and the current sample, then corrects with the pose. The first call only initialises
    (``X = [pose, r0, b0]``) and corrects.
    """

    def __init__(self, r0: float, b0: float, dt: float, noise: EKFNoise | None = None) -> None:
        if not (math.isfinite(dt) and dt > 0):
            raise ValueError(f"OdometryEKF.dt must be a finite number > 0 [s], got {dt!r}")
        if not (r0 > 0 and b0 > 0):
            raise ValueError(f"OdometryEKF needs r0 > 0 and b0 > 0, got r0={r0!r}, b0={b0!r}")
        self.r0, self.b0, self.dt = float(r0), float(b0), float(dt)
        self.noise = EKFNoise() if noise is None else noise
        self.x: np.ndarray | None = None
        self.p: np.ndarray | None = None
        self._prev: np.ndarray | None = None

    def step(self, pose: np.ndarray, om_r: np.ndarray, om_l: np.ndarray) -> np.ndarray:
        pose = np.atleast_2d(np.asarray(pose, dtype=float))
        om = np.column_stack([np.atleast_1d(om_r), np.atleast_1d(om_l)]).astype(float)
        if self.x is None or self._prev is None or self.p is None:
            self.x, self.p = ekf_initial(pose, self.r0, self.b0, self.noise)
        else:
            avg = 0.5 * (self._prev + om)
            self.x, self.p = ekf_predict(self.x, self.p, avg[:, 0], avg[:, 1], self.dt, self.noise)
        self._prev = om
        self.x, self.p = ekf_update(self.x, self.p, pose, self.noise)
        return self.x
