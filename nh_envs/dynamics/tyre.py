"""The pymunk plant's wheel-ground contact: one impulse step on the chassis velocities.

Pure float math, no pymunk (docs/models.md, "Pymunk plant"; the model is written out in
:mod:`nh_envs.dynamics.pymunk_plant`'s docstring): after each engine substep the drive and
shaft-friction impulses of both wheels (with the wheels' spin inertia) and the lateral tyre
impulse, clipped to the Coulomb limit and applied along the mid-substep axle, give the new body
velocities ``(u, w, ω)`` of P0.

State
    ``(u, w, ω)`` forward and lateral velocity of P0 [m/s] and yaw rate [rad/s]; the wheel
    spins ``Ω_i`` [rad/s] before the substep.
Input
    ``τ = (τR, τL)`` [N m] (saturated by the plant), ``τ_d = (d_v, d_ω)`` [N, N m].
Parameters
    :class:`Row`: one robot's numbers as floats.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from ..params import Robot
from . import rigid
from .inputs import Inputs

__all__ = ["Row", "ROW_FIELDS", "row_params", "contact_impulse"]


@dataclass(frozen=True, slots=True)
class Row:
    """One robot's numbers as floats (a row of the robot parameters), under the names of
    :class:`~nh_envs.params.RobotParams`, so the rigid plant's formulas read it as a robot."""

    mass: float  # m [kg]
    inertia: float  # I_G [kg m²]
    com_offset: float  # a [m]
    wheel_radius: float  # r [m]
    half_track: float  # b [m]
    wheel_inertia: float  # I_w [kg m²]
    viscous_friction: float  # c_v [N m s]
    coulomb_friction: float  # c_c [N m]
    coulomb_speed: float  # Ω_s [rad/s]


ROW_FIELDS = tuple(f.name for f in dataclasses.fields(Row))


def contact_impulse(
    vel: tuple[float, float, float],
    spins: tuple[float, float],
    inputs: Inputs,
    p: Row,
    j_max: float,
    h: float,
    tilt: float = 0.0,
) -> tuple[float, float, float]:
    """The chassis velocities ``(u⁺, w⁺, ω⁺)`` after one wheel-contact impulse step (module
    docstring): ``vel = (u, w, ω)`` after the pymunk substep, ``spins = (ΩR, ΩL)`` the wheel
    spins before it, ``inputs`` the torques (saturated) and the disturbance, ``j_max = µ_f m
    g h`` the Coulomb limit of the lateral impulse, ``tilt`` = δ the axle's turn from
    mid-substep to the end pose [rad]."""
    u, w, om = vel
    om_r, om_l = spins
    tau_r, tau_l, d_v, d_w = inputs
    r, b, m, a = p.wheel_radius, p.half_track, p.mass, p.com_offset
    # shaft friction τ_f(Ω) and k_i = I_w + h ∂τ_f/∂Ω (linearly implicit)
    f_r = rigid.shaft_friction(om_r, p, math)
    f_l = rigid.shaft_friction(om_l, p, math)
    k_r = p.wheel_inertia + h * rigid.shaft_friction_slope(om_r, p, math)
    k_l = p.wheel_inertia + h * rigid.shaft_friction_slope(om_l, p, math)
    # A = M0 + Σ k_i/r² e_i e_iᵀ = [[a11, 0, a13], [0, m, m a], [a13, m a, a33]]
    ma = m * a
    i_0 = p.inertia + ma * a
    rr = r * r
    s_k = (k_r + k_l) / rr
    a11 = m + s_k
    a13 = b * (k_r - k_l) / rr
    a33 = i_0 + b * b * s_k
    # right-hand side without J: M0 ν' + Σ e_i [h n_i + k_i Ω_i]/r + h d
    q_r = (h * (tau_r - f_r) + k_r * om_r) / r
    q_l = (h * (tau_l - f_l) + k_l * om_l) / r
    b1 = m * u + q_r + q_l + h * d_v
    b2 = m * w + ma * om
    b3 = ma * w + i_0 * om + b * (q_r - q_l) + h * d_w
    # A⁻¹ by cofactors (A is symmetric positive definite)
    c11 = m * a33 - ma * ma
    c12 = ma * a13
    c13 = -m * a13
    c22 = a11 * a33 - a13 * a13
    c23 = -a11 * ma
    c33 = a11 * m
    inv = 1.0 / (a11 * c11 + a13 * c13)
    u1 = (c11 * b1 + c12 * b2 + c13 * b3) * inv
    w1 = (c12 * b1 + c22 * b2 + c23 * b3) * inv
    om1 = (c13 * b1 + c23 * b2 + c33 * b3) * inv
    # lateral impulse J along e_J = (sin δ, cos δ, 0), δ = tilt (the axle at mid-substep):
    # cancel w⁺ within the Coulomb limit (A⁻¹ e_J = (g1, g2, g3)/det)
    g1, g2, g3 = _along(tilt, c11, c12, c13, c22, c23)
    j = -w1 / g2  # J·inv
    j_lim = j_max * inv
    if -j_lim <= j <= j_lim:  # the tyres grip: the constraint holds exactly
        return u1 + j * g1, 0.0, om1 + j * g3
    # skid: Coulomb sliding friction against the slip, tilted by the share f of the grip
    # impulse it supplies (module docstring)
    g1, g2, g3 = _along(tilt * j_lim / abs(j), c11, c12, c13, c22, c23)
    j = j_lim if w1 < 0.0 else -j_lim
    return u1 + j * g1, w1 + j * g2, om1 + j * g3


def _along(
    tilt: float, c11: float, c12: float, c13: float, c22: float, c23: float
) -> tuple[float, float, float]:
    """``det A · A⁻¹ e_J`` for ``e_J = (sin δ, cos δ, 0)``, from the cofactors of ``A``."""
    sd, cd = math.sin(tilt), math.cos(tilt)
    return sd * c11 + cd * c12, sd * c12 + cd * c22, sd * c13 + cd * c23


def row_params(robot: Robot, i: int) -> Row:
    def get(name: str) -> float:
        v = getattr(robot, name)
        return float(v[i]) if isinstance(v, np.ndarray) and v.ndim else float(v)

    return Row(*(get(name) for name in ROW_FIELDS))
