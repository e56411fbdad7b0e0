"""Adaptive chained-form tracking controller with unknown inertia (Dong & Xu 2001).

Source
    W. Dong and W. L. Xu (2001), "Adaptive tracking control of uncertain nonholonomic dynamic
    system", IEEE Trans. Automatic Control 46(3), pp. 450-454: Theorem 1, eqs. (7)-(18), and the
    simulation of §IV. Restated in this project's heading convention in ``docs/controllers.md``
    §4 (the paper writes the heading along ``(−sin θ', cos θ')``).

Glossary
    ``q = (x, y, θ)``        measured pose of the axle midpoint [m, m, rad]
    ``ν = (v, ω)``           measured body velocities [m/s, rad/s]
    ``x = (x1, x2, x3)``     chained-form state: ``x1 = θ``, ``x2 = x sin θ − y cos θ``,
                             ``x3 = x cos θ + y sin θ`` (eq. (7), m = 1, n1 = 3)
    ``u = (u1, u2)``         chained-form inputs ``u1 = ω``, ``u2 = v − ω x2`` (eq. (9):
                             ``ẋ1 = u1, ẋ2 = u1 x3, ẋ3 = u2``)
    ``z, w``                 the same map applied to the reference (eqs. (12)-(13)), ``w1 = ω_r``,
                             ``w2 = v_r − ω_r z2``
    ``y = x − z``            (heading component wrapped to (−π, π]); ``α3 = −k2 y2 w1``
    ``e = y − α``            new tracking errors (eq. (15)): ``e1 = y1, e2 = y2,
                             e3 = y3 + k2 w1 y2``
    ``η``                    internal reference of ``u`` (eq. (16)); ``η̇`` its closed-form rate
    ``Λ``                    cross term against peaking (Remark 4)
    ``p``                    auxiliary state, ``ṗ = −k0 p − Λ1`` (eq. (17))
    ``a = (m, I)``           unknown inertia parameters [kg, kg m²]; ``â`` their estimate
    ``M2, C2, B2, Y2``       chained-form dynamics and regressor (eq. (10), Property 4)
    ``R, L``                 wheel radius and half axle [m]: the nominal robot's (known)
    ``k0..k3, Kp, Γ``        gains (§IV: all 5, ``Kp = 5 I``, ``Γ = I``)

Chained-form dynamics of the §IV robot (``M = diag(m, m, I)``, ``d = 0``), derived from
eq. (10) (``docs/controllers.md`` §4)::

    M2 = [[m x2² + I, m x2], [m x2, m]],     C2 = [[m x2 ẋ2, 0], [m ẋ2, 0]],     G2 = 0
    B2 = (1/R) [[x2 + L, x2 − L], [1, 1]]
    M2 ξ̇ + C2 ξ = Y2(x, ẋ, ξ, ξ̇) a,   Y2 = [[x2² ξ̇1 + x2 ξ̇2 + x2 ẋ2 ξ1, ξ̇1],
                                          [x2 ξ̇1 + ξ̇2 + ẋ2 ξ1,         0  ]]

With a wheel inertia ``I_w`` the same equations hold with ``a = (M̄₁₁, M̄₂₂)`` (the reduced
inertias of ``docs/models.md``, "Rigid model"); shaft friction is not modelled by this controller.

Control law (Theorem 1, eqs. (16)-(18), n1 = 3, l = 1)::

    η1 = w1 + p
    η2 = w2 − e2 w1 − k3 e3 − k2 y2 ẇ1 − k2 w1² y3
    Λ1 = k1 e1 + e2 x3 + k2 w1 e3 x3,     Λ2 = e3
    ṗ  = −k0 p − Λ1                                                        (eq. (17))
    τ  = B2⁻¹ [M̂2 η̇ + Ĉ2 η − Kp (u − η) − Λ]                              (eq. (16))
    dâ/dt = −Γ⁻¹ Y2ᵀ(x, ẋ, η, η̇) (u − η)                                  (eq. (18))

and ``η̇`` in closed form (*derived*: ẋ from eq. (9) with the measured ``u``, ż from eq. (13),
``ẅ1 = ω̈_r`` from the reference)::

    ẏ2 = u1 x3 − w1 z3,  ẏ3 = u2 − w2,  ė3 = ẏ3 + k2 ẇ1 y2 + k2 w1 ẏ2
    ẇ2 = v̇_r − ω̇_r z2 − ω_r w1 z3
    η̇1 = ẇ1 + ṗ
    η̇2 = ẇ2 − ẏ2 w1 − e2 ẇ1 − k3 ė3 − k2 ẏ2 ẇ1 − k2 y2 ẅ1 − 2 k2 w1 ẇ1 y3 − k2 w1² ẏ3

Discrete time (the one deviation from the paper, ``docs/controllers.md`` §4). The torque is held
over the control period and ``â, p`` advance by explicit Euler. The adaptation loop is fast and
nearly undamped (the regressor peaks in the hundreds in the first 0.05 s), so with the paper's
``Γ = I`` the paper case converges only for dt ≤ 0.005 s and diverges at dt = 0.02 s within a
fraction of a second (``tests/test_baselines_papers.py`` measures both). The defaults are therefore
discrete-time-safe: ``Γ = 100 I`` (slower adaptation) and a projection keeping ``m̂, Î ≥ a_min``
(the true ``a`` is positive, so the projection never increases the Lyapunov function of eq. (20));
``â(0)`` defaults to the nominal robot's ``(M̄₁₁, M̄₂₂)``. The paper's gains (``Γ = I``,
``â(0) = (0.5, 0.5)``, no projection) are the named preset ``"paper"``:
``make_baseline("dong_xu_adaptive", env, preset="paper")``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from types import ModuleType
from typing import Any, NamedTuple

import numpy as np

from nh_envs.sim.tasks import wrap_angle
from nh_envs.validation import boolean, choice, pair, real_fields

from .base import Baseline, register_baseline

__all__ = [
    "DongXuGains",
    "GAIN_PRESETS",
    "chained_state",
    "chained_inputs",
    "chained_dynamics",
    "regressor",
    "input_matrix_inverse",
    "ChainedErrors",
    "chained_errors",
    "internal_reference",
    "dong_xu_law",
    "DongXuAdaptive",
]


#: ``kp``, ``gamma`` and ``a0``: one number (used for both entries) or two, each > 0
_POSITIVE_PAIR: dict[str, Any] = {"broadcast": True, "lo": 0.0, "lo_open": True}


@dataclass(frozen=True, slots=True)
class DongXuGains:
    """Gains of Theorem 1. Defaults: Dong & Xu (2001), §IV except ``gamma`` and ``projection``
    (module docstring: discrete-time safety) and ``a0`` (``None`` = the nominal robot's inertias).
    """

    k0: float = 5.0  # gain of the auxiliary state p [1/s] (§IV)
    k1: float = 5.0  # gain of e1 [1/s] (§IV)
    k2: float = 5.0  # k_{2,1}, gain of e2 [1/m] (§IV)
    k3: float = 5.0  # k_{3,1}, gain of e3 [1/s] (§IV)
    kp: tuple[float, float] = (5.0, 5.0)  # diag of Kp (§IV)
    gamma: tuple[float, float] = (100.0, 100.0)  # diag of Γ; §IV: (1, 1) (preset "paper")
    a0: tuple[float, float] | None = None  # â(0) = (m̂, Î) [kg, kg m²]; None: nominal M̄₁₁, M̄₂₂
    projection: bool = True  # keep m̂, Î >= a_min (the paper has none)
    a_min: float = 1e-3  # floor of the projection [kg, kg m²]

    def __post_init__(self) -> None:
        o = "DongXuGains"
        skip = ("kp", "gamma", "a0", "projection")
        real_fields(self, positive_only=True, optional=False, skip=skip)
        object.__setattr__(self, "kp", pair(f"{o}.kp", self.kp, **_POSITIVE_PAIR))
        object.__setattr__(self, "gamma", pair(f"{o}.gamma", self.gamma, **_POSITIVE_PAIR))
        if self.a0 is not None:  # None: the nominal robot's inertias
            object.__setattr__(self, "a0", pair(f"{o}.a0", self.a0, **_POSITIVE_PAIR))
        boolean(f"{o}.projection", self.projection)

    @classmethod
    def preset(cls, name: str, **overrides: Any) -> DongXuGains:
        """A named preset of :data:`GAIN_PRESETS` with optional field overrides."""
        base = GAIN_PRESETS[choice("DongXuGains preset", name, sorted(GAIN_PRESETS))]
        return dataclasses.replace(base, **overrides)


#: named gain sets: "paper" is Dong & Xu (2001), §IV exactly; "safe" the discrete-time-safe defaults
GAIN_PRESETS: dict[str, DongXuGains] = {
    "paper": DongXuGains(gamma=(1.0, 1.0), a0=(0.5, 0.5), projection=False),
    "safe": DongXuGains(),
}


# -- the chained form (Dong & Xu (2001), eqs. (7), (9), (10), (12)-(13)) -----------------------
def chained_state(x: Any, y: Any, th: Any, m: ModuleType = np) -> tuple[Any, Any, Any]:
    """``(x1, x2, x3) = (θ, x sin θ − y cos θ, x cos θ + y sin θ)`` (eq. (7), this convention)."""
    s, c = m.sin(th), m.cos(th)
    return th, x * s - y * c, x * c + y * s


def chained_inputs(v: Any, w: Any, x2: Any) -> tuple[Any, Any]:
    """``(u1, u2) = (ω, v − ω x2)`` (eq. (7)); inverse ``v = u2 + u1 x2``, ``ω = u1``."""
    return w, v - w * x2


def chained_dynamics(
    x2: Any, dx2: Any, a: np.ndarray
) -> tuple[tuple[Any, Any, Any, Any], tuple[Any, Any]]:
    """``M2`` entries ``(m11, m12, m21, m22)`` and the nonzero column of ``C2`` ``(c11, c21)``
    for parameters ``a = (m, I)`` ``(..., 2)`` (eq. (10), ``docs/controllers.md`` §4)."""
    mass, inertia = a[..., 0], a[..., 1]
    m12 = mass * x2
    return (m12 * x2 + inertia, m12, m12, mass + 0.0 * x2), (m12 * dx2, mass * dx2)


def regressor(x2: Any, dx2: Any, xi1: Any, xi2: Any, dxi1: Any, dxi2: Any) -> tuple[Any, Any, Any]:
    """The nonzero entries ``(Y11, Y12, Y21)`` of ``Y2(x, ẋ, ξ, ξ̇)`` (``Y22 = 0``), with
    ``M2 ξ̇ + C2 ξ = Y2 a`` (Dong & Xu (2001), Property 4)::

        Y11 = x2² ξ̇1 + x2 ξ̇2 + x2 ẋ2 ξ1,   Y12 = ξ̇1,   Y21 = x2 ξ̇1 + ξ̇2 + ẋ2 ξ1
    """
    y21 = x2 * dxi1 + dxi2 + dx2 * xi1
    return x2 * y21, dxi1, y21


def input_matrix_inverse(x2: Any, r: float, half: float, f1: Any, f2: Any) -> tuple[Any, Any]:
    """``τ = B2⁻¹ f`` with ``B2 = (1/R)[[x2 + L, x2 − L], [1, 1]]``, ``det B2 = 2L/R²``:
    ``B2⁻¹ = (R/2L) [[1, −(x2 − L)], [−1, x2 + L]]``."""
    k = r / (2.0 * half)
    return k * (f1 - (x2 - half) * f2), k * (-f1 + (x2 + half) * f2)


class ChainedErrors(NamedTuple):
    """Chained-form quantities at one instant (``(n,)`` arrays)."""

    x2: np.ndarray
    x3: np.ndarray
    u1: np.ndarray
    u2: np.ndarray
    z2: np.ndarray
    z3: np.ndarray
    w1: np.ndarray
    w2: np.ndarray
    y1: np.ndarray
    y2: np.ndarray
    y3: np.ndarray
    e1: np.ndarray
    e2: np.ndarray
    e3: np.ndarray


def chained_errors(
    x: Any,
    y: Any,
    th: Any,
    v: Any,
    w: Any,
    xr: Any,
    yr: Any,
    thr: Any,
    vr: Any,
    wr: Any,
    k2: float,
) -> ChainedErrors:
    """``x, u, z, w, y = x − z`` and ``e = y − α`` (eqs. (7), (12), (15); ``y1`` wrapped)."""
    _, x2, x3 = chained_state(x, y, th, np)
    _, z2, z3 = chained_state(xr, yr, thr, np)
    u1, u2 = chained_inputs(v, w, x2)
    w1, w2 = chained_inputs(vr, wr, z2)
    y1 = wrap_angle(th - thr, np)
    y2, y3 = x2 - z2, x3 - z3
    return ChainedErrors(x2, x3, u1, u2, z2, z3, w1, w2, y1, y2, y3, y1, y2, y3 + k2 * w1 * y2)


def internal_reference(
    c: ChainedErrors, p: Any, dwr: Any, ddwr: Any, dvr: Any, g: DongXuGains
) -> tuple[Any, Any, Any, Any, Any, Any, Any]:
    """``(η1, η2, η̇1, η̇2, Λ1, Λ2, ṗ)`` (eqs. (16)-(17); η̇ derived, module docstring)."""
    k0, k1, k2, k3 = g.k0, g.k1, g.k2, g.k3
    w1, dw1 = c.w1, dwr
    lam1 = k1 * c.e1 + c.e2 * c.x3 + k2 * w1 * c.e3 * c.x3
    lam2 = c.e3
    dp = -k0 * p - lam1
    eta1 = w1 + p
    eta2 = c.w2 - c.e2 * w1 - k3 * c.e3 - k2 * c.y2 * dw1 - k2 * w1 * w1 * c.y3
    dy2 = c.u1 * c.x3 - w1 * c.z3
    dy3 = c.u2 - c.w2
    de3 = dy3 + k2 * dw1 * c.y2 + k2 * w1 * dy2
    dw2 = dvr - dw1 * c.z2 - w1 * w1 * c.z3
    deta1 = dw1 + dp
    deta2 = (
        dw2 - dy2 * w1 - c.e2 * dw1 - k3 * de3 - k2 * dy2 * dw1 - k2 * c.y2 * ddwr
        - 2.0 * k2 * w1 * dw1 * c.y3 - k2 * w1 * w1 * dy3
    )  # fmt: skip
    return eta1, eta2, deta1, deta2, lam1, lam2, dp


def dong_xu_law(
    c: ChainedErrors,
    dvr: Any,
    dwr: Any,
    ddwr: Any,
    a_hat: np.ndarray,
    p: Any,
    g: DongXuGains,
    r: float,
    half: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Torques ``(n, 2)`` and the rates ``(dâ/dt (n, 2), ṗ (n,))`` of Theorem 1 (eqs. (16)-(18)).

    ``c`` are the chained-form errors of the measurement (:func:`chained_errors`), ``dvr, dwr,
    ddwr`` the reference's ``v̇_r, ω̇_r, ω̈_r``; ``a_hat`` ``(n, 2)`` and ``p`` ``(n,)`` the
    adaptive state; ``r, half`` the wheel radius ``R`` and half axle ``L`` (known).
    """
    eta1, eta2, deta1, deta2, lam1, lam2, dp = internal_reference(c, p, dwr, ddwr, dvr, g)
    dx2 = c.u1 * c.x3  # ẋ2 = u1 x3 (eq. (9))
    ut1, ut2 = c.u1 - eta1, c.u2 - eta2  # ũ = u − η
    (m11, m12, m21, m22), (c11, c21) = chained_dynamics(c.x2, dx2, a_hat)
    f1 = m11 * deta1 + m12 * deta2 + c11 * eta1 - g.kp[0] * ut1 - lam1
    f2 = m21 * deta1 + m22 * deta2 + c21 * eta1 - g.kp[1] * ut2 - lam2
    tau_r, tau_l = input_matrix_inverse(c.x2, r, half, f1, f2)
    y11, y12, y21 = regressor(c.x2, dx2, eta1, eta2, deta1, deta2)
    # −Γ⁻¹ Y2ᵀ ũ (eq. (18))
    da = np.stack([-(y11 * ut1 + y21 * ut2) / g.gamma[0], -(y12 * ut1) / g.gamma[1]], axis=-1)
    return np.stack([tau_r, tau_l], axis=-1), da, dp


@register_baseline("dong_xu_adaptive")
class DongXuAdaptive(Baseline):
    """Dong & Xu (2001), Theorem 1: adaptive chained-form tracking with unknown ``(m, I)``.

    Internal state per env: the estimate ``â`` ``(n, 2)`` and the auxiliary ``p`` ``(n,)``,
    advanced by explicit Euler at the control period. ``preset="paper"`` selects the paper's
    §IV gains (:data:`GAIN_PRESETS`); other keywords override single fields.
    """

    tasks = ("tracking",)
    Gains = DongXuGains

    def _make_gains(self, gains: dict[str, Any]) -> Any:
        preset = gains.pop("preset", None)
        g = super()._make_gains(gains)
        if preset is None:
            return g
        changed = {k: getattr(g, k) for k in gains}
        return DongXuGains.preset(preset, **changed)

    def initial_state(self, n: int) -> dict[str, np.ndarray]:
        a0 = self.gains.a0
        if a0 is None:
            a0 = (self.nominal.mass_eff, self.nominal.inertia_eff)
        return {"a_hat": np.tile(np.asarray(a0, dtype=float), (n, 1)), "p": np.zeros(n)}

    def act(self, obs: np.ndarray, st: dict[str, np.ndarray]) -> np.ndarray:
        col, g, nom = self.col, self.gains, self.nominal
        c = chained_errors(
            col(obs, "x"),
            col(obs, "y"),
            col(obs, "theta"),
            col(obs, "v"),
            col(obs, "omega"),
            col(obs, "ref_x"),
            col(obs, "ref_y"),
            col(obs, "ref_theta"),
            col(obs, "ref_v"),
            col(obs, "ref_omega"),
            g.k2,
        )
        tau, da, dp = dong_xu_law(
            c,
            col(obs, "ref_dv"),
            col(obs, "ref_domega"),
            col(obs, "ref_ddomega"),
            st["a_hat"],
            st["p"],
            g,
            nom.wheel_radius,
            nom.half_track,
        )
        a_new = st["a_hat"] + self.dt * da
        if g.projection:
            a_new = np.maximum(a_new, g.a_min)
        st["a_hat"] = a_new
        st["p"] = st["p"] + self.dt * dp
        return tau
