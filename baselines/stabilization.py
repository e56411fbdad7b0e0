"""Point stabilization by tracking a time-varying virtual reference cart (parking).

Source
    R. Fierro and F. L. Lewis, "Control of a nonholonomic mobile robot: backstepping kinematics
    into dynamics", J. Robotic Systems 14(3), 1997 (seed 001), §4.2 (eqs. 40-42, 54) and §5.2;
    the cart idea is from C. Canudas de Wit et al. (001's ref. 4). Restated in
    ``shared/spec/controllers.md`` §7.

Glossary
    ``q_t = (x_t, y_t, θ_t)``   target pose, read from the measurement's ``ref_x, ref_y,
                                ref_theta`` (the parking task publishes the target there)
    ``q' = (x', y', θ')``       robot pose in the target frame (the law is written for a target
                                at the origin; velocities are frame-invariant)
    ``x_r``                     virtual cart position on the target's x-axis; the cart pose is
                                ``q_r = (x_r, 0, 0)``, its velocities ``ν_r = (v_r, 0)`` (eq. 40)
    ``e = (e1, e2, e3)``        robot-frame error to the cart (001 eq. 19), ``‖e‖`` its norm
    ``v_r = −k5 x_r + g(e, t)`` cart speed (001 eq. 41), ``v̇_r = −k5 v_r + ġ``
    ``g``                       the excitation that keeps the cart moving while the robot is away:
                                ``"quadratic"``: ``g = ‖e‖² sin t`` (eq. 42),
                                ``ġ = 2 (e · ė) sin t + ‖e‖² cos t``;
                                ``"switched"``: ``g = sin t`` if ``‖e‖ ≥ ε1`` else 0 (eq. 54),
                                ``ġ = cos t`` outside the ball (the jump at its boundary is ignored)
    ``k1..k4, NN gains``        those of :mod:`baselines.backstepping` / :mod:`baselines.nn_backstepping`

The robot tracks the cart with the backstepping law (variant ``"backstepping"``, nominal model)
or with the NN law (variant ``"nn"``, the default, as in 001 §5.2: the cart's ``ν_c, ν̇_c`` go
into the network input). The cart is integrated per env by explicit Euler at the control
period, ``x_r ← x_r + v_r dt``, from ``x_r(0) = 0`` (the cart starts at the target). Expected
(001 §5.2): practical stabilization, a small neighbourhood of the target, with forward and
backward manoeuvres.

Gains: 001 §5.2, ``k = (10, 5, 4)``, ``K4 = diag(25, 25)``, ``k5 = 1``, NN as in §4.3 (with
:mod:`baselines.nn_backstepping`'s ``K_z``, ``Z_M``). Chosen: ``g = "quadratic"`` (eq. 42). The
switched law of eq. 54 is available, but as extracted (a unit excitation ``sin t`` until
``‖e‖ < ε1``) it keeps the cart swinging and the robot never enters a small ball
(``tests/test_baselines_fierro.py::test_parking_switched_excitation_stays_outside_a_small_ball``),
while eq. 42's excitation fades with the error: from (−1, 1, 0) the robot settles inside
5 cm / 5° by ≈ 10 s with both variants (``test_fierro_parking_settles_in_a_small_ball``).
Once ``v_r → 0`` the ``e2`` feedback ``k2 v_r e2`` vanishes, so the robot stops at a small
residual error instead of converging: practical, not asymptotic, stabilization (001 §5.2).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from nh_envs.tasks import to_body_frame, tracking_errors, wrap_angle

from .backstepping import backstepping_law, command_and_rate
from .base import Baseline, register_baseline
from .kanayama import (
    Measured,
    check_positive_gains,
    error_rates,
    lib,
    read_measurement,
    torque_rows,
)
from .nn_backstepping import (
    NNGains,
    generalized_to_wheel,
    initial_weights,
    network_inputs,
    nn_control,
)

__all__ = [
    "StabilizationGains",
    "target_frame",
    "cart_speed",
    "cart_measurement",
    "FierroStabilization",
]

_VARIANTS = ("nn", "backstepping")
_G_FUNCTIONS = ("quadratic", "switched")


@dataclass(frozen=True, slots=True)
class StabilizationGains:
    """001 §5.2 gains plus the cart excitation (module docstring)."""

    variant: str = "nn"  # "nn" (001 §5.2) or "backstepping" (001 §3 law on the cart)
    g_function: str = "quadratic"  # "quadratic" (eq. 42) or "switched" (eq. 54)
    eps1: float = 0.02  # ε1 of eq. 54 (switched only), radius in the mixed norm ‖e‖
    k1: float = 10.0  # [1/s]
    k2: float = 5.0  # [1/m^2]
    k3: float = 4.0  # [1/m]
    k4: float = 25.0  # K4 = k4 I [1/s] (backstepping) / [N s/m] (NN)
    k5: float = 1.0  # cart decay rate [1/s] (eq. 41)
    n_hidden: int = 10  # Nh
    f_rate: float = 10.0  # F = f I [1/s]
    g_rate: float = 10.0  # G = g I [1/s]
    kappa: float = 0.1  # κ
    kz: float = 1.25  # K_z (nn_backstepping's choice)
    z_m: float = 20.0  # Z_M (nn_backstepping's choice)
    v_init_std: float = 0.3  # σ_V of V̂(0)

    def __post_init__(self) -> None:
        if self.variant not in _VARIANTS:
            raise ValueError(
                f"StabilizationGains.variant must be one of {_VARIANTS}, got {self.variant!r}"
            )
        if self.g_function not in _G_FUNCTIONS:
            raise ValueError(
                f"StabilizationGains.g_function must be one of {_G_FUNCTIONS}, "
                f"got {self.g_function!r}"
            )
        check_positive_gains(self)

    def nn(self) -> NNGains:
        """The :class:`~baselines.nn_backstepping.NNGains` of the NN variant."""
        return NNGains(
            k1=self.k1, k2=self.k2, k3=self.k3, k4=self.k4, n_hidden=self.n_hidden,
            f_rate=self.f_rate, g_rate=self.g_rate, kappa=self.kappa, kz=self.kz, z_m=self.z_m,
            v_init_std=self.v_init_std,
        )  # fmt: skip


def target_frame(z: Measured) -> tuple[Any, Any, Any]:
    """The robot pose in the frame of the target ``(ref_x, ref_y, ref_theta)``."""
    m = lib(z.x)
    xp, yp = to_body_frame(z.x - z.xr, z.y - z.yr, z.thr, m)
    return xp, yp, wrap_angle(z.theta - z.thr, m)


def cart_speed(
    xr: Any, e: tuple[Any, Any, Any], v: Any, w: Any, t: Any, g: StabilizationGains
) -> tuple[Any, Any]:
    """``(v_r, v̇_r)`` of the cart: ``v_r = −k5 x_r + g(e, t)`` (001 eqs. 41, 42 / 54)."""
    m = lib(xr)
    e1, e2, e3 = e
    norm2 = e1 * e1 + e2 * e2 + e3 * e3
    if g.g_function == "quadratic":  # eq. 42
        vr = -g.k5 * xr + norm2 * m.sin(t)
        de1, de2, de3 = error_rates(e1, e2, e3, v, w, vr, 0.0, m)
        dg = 2.0 * (e1 * de1 + e2 * de2 + e3 * de3) * m.sin(t) + norm2 * m.cos(t)
    else:  # eq. 54
        outside = 1.0 * (norm2 >= g.eps1 * g.eps1)
        vr = -g.k5 * xr + outside * m.sin(t)
        dg = outside * m.cos(t)
    return vr, -g.k5 * vr + dg


def cart_measurement(z: Measured, xr: Any, g: StabilizationGains) -> Measured:
    """The measurement as seen in the target frame with the cart as the reference (eq. 40)."""
    xp, yp, thp = target_frame(z)
    zero = 0.0 * xr
    e = tracking_errors(xp, yp, thp, xr, zero, zero, lib(xr))
    vr, dvr = cart_speed(xr, e, z.v, z.w, z.t, g)
    return z._replace(
        x=xp, y=yp, theta=thp, xr=xr, yr=zero, thr=zero, vr=vr, wr=zero, dvr=dvr, dwr=zero
    )


@register_baseline("fierro_stabilization")
class FierroStabilization(Baseline):
    """001 §4.2/§5.2 practical point stabilization with a virtual reference cart.

    Internal state per env: the cart position ``x_r`` and, for the NN variant, the weights.
    Model knowledge: the NN variant uses only ``B̄`` (``r, b``); the backstepping variant the
    nominal ``M̄, C, F``.
    """

    tasks = ("parking",)
    Gains = StabilizationGains

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._nn = self.gains.nn() if self.gains.variant == "nn" else None

    def initial_state(self, n: int) -> dict[str, np.ndarray]:
        st = {"xr": np.zeros(n)}
        if self._nn is not None:
            st["W"], st["V"] = initial_weights(n, self._nn, np.random.default_rng(self.seed))
        return st

    def act(self, obs: np.ndarray, st: dict[str, np.ndarray]) -> np.ndarray:
        meas = read_measurement(self, obs)
        xr = float(st["xr"][0]) if isinstance(meas.x, float) else st["xr"]
        z = cart_measurement(meas, xr, self.gains)
        vc, wc, dvc, dwc = command_and_rate(z, self.gains)
        p = self.nominal
        if self._nn is None:
            tau_r, tau_l = backstepping_law(z.v, z.w, vc, wc, dvc, dwc, self.gains.k4, p)
        else:
            x = network_inputs(z.v, z.w, vc, wc, dvc, dwc)
            ec = torque_rows(vc - z.v, wc - z.w)
            tau_bar, st["W"], st["V"] = nn_control(x, ec, st["W"], st["V"], self._nn, self.dt)
            tau_r, tau_l = generalized_to_wheel(
                tau_bar[:, 0], tau_bar[:, 1], p.wheel_radius, p.half_track
            )
        st["xr"] = np.reshape(xr + self.dt * z.vr, -1)  # ẋ_r = v_r (eq. 40), explicit Euler
        return torque_rows(tau_r, tau_l)
