"""Point stabilization by tracking a time-varying virtual reference cart (parking).

Source
    R. Fierro and F. L. Lewis (1997), "Control of a nonholonomic mobile robot: backstepping
    kinematics into dynamics", J. Robotic Systems 14(3): §4.2 (eqs. (40)-(42), (54)) and §5.2;
    the cart idea is from C. Canudas de Wit et al. (Fierro & Lewis's ref. 4). Restated in
    ``docs/controllers.md`` §7.

Glossary
    ``q_t = (x_t, y_t, θ_t)``   target pose, read from the measurement's ``ref_x, ref_y,
                                ref_theta`` (the parking task publishes the target there)
    ``q' = (x', y', θ')``       robot pose in the target frame (the law is written for a target
                                at the origin; velocities are frame-invariant)
    ``x_r``                     virtual cart position on the target's x-axis; the cart pose is
                                ``q_r = (x_r, 0, 0)``, its velocities ``ν_r = (v_r, 0)`` (eq. (40))
    ``e = (e1, e2, e3)``        robot-frame error to the cart (eq. (19)), ``‖e‖`` its norm
    ``v_r = −k5 x_r + g(e, t)`` cart speed (eq. (41)), ``v̇_r = −k5 v_r + ġ``
    ``g``                       the excitation that keeps the cart moving while the robot is away:
                                ``"quadratic"``: ``g = ‖e‖² sin t`` (eq. (42)),
                                ``ġ = 2 (e · ė) sin t + ‖e‖² cos t``;
                                ``"switched"``: ``g = sin t`` if ``‖e‖ ≥ ε1`` else 0 (eq. (54)),
                                ``ġ = cos t`` outside the ball (the jump at its boundary is ignored)
    ``k1..k4, NN gains``        those of :mod:`baselines.backstepping` /
                                :mod:`baselines.nn_backstepping`

The robot tracks the cart with the backstepping law (variant ``"backstepping"``, nominal model)
or with the NN law (variant ``"nn"``, the default, as in §5.2: the cart's ``ν_c, ν̇_c`` go
into the network input). The cart is integrated per env by explicit Euler at the control
period, ``x_r ← x_r + v_r dt``, from ``x_r(0) = 0`` (the cart starts at the target). Expected
(§5.2): practical stabilization, a small neighbourhood of the target, with forward and
backward manoeuvres.

Gains: Fierro & Lewis (1997), §5.2, ``k = (10, 5, 4)``, ``K4 = diag(25, 25)``, ``k5 = 1``, NN as in
§4.3 (with :mod:`baselines.nn_backstepping`'s ``K_z``, ``Z_M`` and weight projection ``Z_B``).
Chosen: ``g = "quadratic"`` (eq. (42)). The switched law of eq. (54) is available, but as
extracted (a unit excitation ``sin t`` until ``‖e‖ < ε1``) it keeps the cart swinging and the
robot never enters a small ball
(``tests/test_baselines_fierro.py::test_parking_switched_excitation_stays_outside_a_small_ball``),
while eq. (42)'s excitation fades with the error: from (−1, 1, 0) the robot settles inside 5 cm / 5°
by ≈ 10 s with both variants (``test_fierro_parking_settles_in_a_small_ball``). Once ``v_r → 0`` the
``e2`` feedback ``k2 v_r e2`` vanishes, so the robot stops at a small residual error instead of
converging: practical, not asymptotic, stabilization (§5.2).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from nh_envs.sim.tasks import to_body_frame, tracking_errors, wrap_angle
from nh_envs.validation import choice

from .backstepping import backstepping_law, command_and_rate
from .base import Baseline, register_baseline
from .kanayama import error_rates
from .measurement import Measured, lib, read_measurement, torque_rows
from .nn_backstepping import NNGains, check_nn_gains, initial_weights, nn_backstepping_law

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
class StabilizationGains(NNGains):
    """Fierro & Lewis (1997), §5.2 gains (those of :class:`~baselines.nn_backstepping.NNGains`,
    whose ``k1..k4`` the backstepping variant uses too) plus the cart excitation (module
    docstring)."""

    variant: str = "nn"  # "nn" (§5.2) or "backstepping" (the §3 law on the cart)
    g_function: str = "quadratic"  # "quadratic" (eq. (42)) or "switched" (eq. (54))
    eps1: float = 0.02  # ε1 of eq. (54) (switched only), radius in the mixed norm ‖e‖
    k5: float = 1.0  # cart decay rate [1/s] (eq. (41))

    def __post_init__(self) -> None:
        choice("StabilizationGains.variant", self.variant, _VARIANTS)
        choice("StabilizationGains.g_function", self.g_function, _G_FUNCTIONS)
        check_nn_gains(self, skip=("variant", "g_function"))


def target_frame(z: Measured) -> tuple[Any, Any, Any]:
    """The robot pose in the frame of the target ``(ref_x, ref_y, ref_theta)``."""
    m = lib(z.x)
    xp, yp = to_body_frame(z.x - z.xr, z.y - z.yr, z.thr, m)
    return xp, yp, wrap_angle(z.theta - z.thr, m)


def cart_speed(
    xr: Any, e: tuple[Any, Any, Any], v: Any, w: Any, t: Any, g: StabilizationGains
) -> tuple[Any, Any]:
    """``(v_r, v̇_r)`` of the cart: ``v_r = −k5 x_r + g(e, t)`` (eqs. (41), (42) / (54))."""
    m = lib(xr)
    e1, e2, e3 = e
    norm2 = e1 * e1 + e2 * e2 + e3 * e3
    if g.g_function == "quadratic":  # eq. (42)
        vr = -g.k5 * xr + norm2 * m.sin(t)
        de1, de2, de3 = error_rates(e1, e2, e3, v, w, vr, 0.0, m)
        dg = 2.0 * (e1 * de1 + e2 * de2 + e3 * de3) * m.sin(t) + norm2 * m.cos(t)
    else:  # eq. (54)
        outside = 1.0 * (norm2 >= g.eps1 * g.eps1)
        vr = -g.k5 * xr + outside * m.sin(t)
        dg = outside * m.cos(t)
    return vr, -g.k5 * vr + dg


def cart_measurement(z: Measured, xr: Any, g: StabilizationGains) -> Measured:
    """The measurement as seen in the target frame with the cart as the reference (eq. (40))."""
    xp, yp, thp = target_frame(z)
    zero = 0.0 * xr
    e = tracking_errors(xp, yp, thp, xr, zero, zero, lib(xr))
    vr, dvr = cart_speed(xr, e, z.v, z.w, z.t, g)
    return z._replace(
        x=xp, y=yp, theta=thp, xr=xr, yr=zero, thr=zero, vr=vr, wr=zero, dvr=dvr, dwr=zero
    )


@register_baseline("fierro_stabilization")
class FierroStabilization(Baseline):
    """Fierro & Lewis (1997), §4.2/§5.2: practical point stabilization with a virtual cart.

    Internal state per env: the cart position ``x_r`` and, for the NN variant, the weights.
    Model knowledge: the NN variant uses only ``B̄`` (``r, b``); the backstepping variant the
    nominal ``M̄, C, F``.
    """

    tasks = ("parking",)
    Gains = StabilizationGains

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._nn = self.gains.variant == "nn"

    def initial_state(self, n: int) -> dict[str, np.ndarray]:
        st = {"xr": np.zeros(n)}
        if self._nn:
            st["W"], st["V"] = initial_weights(n, self.gains, np.random.default_rng(self.seed))
        return st

    def act(self, obs: np.ndarray, st: dict[str, np.ndarray]) -> np.ndarray:
        meas = read_measurement(self, obs)
        xr = float(st["xr"][0]) if isinstance(meas.x, float) else st["xr"]
        z = cart_measurement(meas, xr, self.gains)
        vc, wc, dvc, dwc = command_and_rate(z, self.gains)
        g, p = self.gains, self.nominal
        if self._nn:
            tau_r, tau_l, st["W"], st["V"] = nn_backstepping_law(
                z.v, z.w, vc, wc, dvc, dwc, st["W"], st["V"], g, p, self.dt
            )
        else:
            tau_r, tau_l = backstepping_law(z.v, z.w, vc, wc, dvc, dwc, g.k4, p)
        st["xr"] = np.reshape(xr + self.dt * z.vr, -1)  # ẋ_r = v_r (eq. (40)), explicit Euler
        return torque_rows(tau_r, tau_l)
