"""Neural-network backstepping with online weight tuning (no model of the robot).

Source
    R. Fierro and F. L. Lewis (1997), "Control of a nonholonomic mobile robot: backstepping
    kinematics into dynamics", J. Robotic Systems 14(3): §4.1 and §4.3, eqs. (36)-(53); the
    tuning law and the robustifying term are those of F. L. Lewis, A. Yesildirek, K. Liu,
    "Multilayer neural-net robot controller with guaranteed tracking performance", IEEE TNN 7(2),
    1996 (Fierro & Lewis's ref. 24). Restated in ``docs/controllers.md`` §3.

Glossary
    ``ν = (v, ω)``                  measured body velocities
    ``ν_c, ν̇_c``                    Kanayama's velocity command and its rate (eqs. (21)-(22))
    ``e_c = ν_c − ν``               velocity tracking error (eq. (43))
    ``x = [1, ν, ν_c, ν̇_c]``        network input (eq. (46)) with the constant 1 of the
                                    thresholds (eq. (37): thresholds are the first rows)
    ``V̂ (7 × Nh), Ŵ (Nh+1 × 2)``    input and output weight estimates (first rows: thresholds)
    ``σ̂ = [1, σ(V̂ᵀx)]``             hidden-layer output, sigmoid ``σ(z) = 1/(1 + e^−z)``
    ``σ̂'``                          its Jacobian ``∂σ̂/∂(V̂ᵀx)``: a zero first row, then
                                    ``diag(σ(1 − σ))``
    ``f̂ = Ŵᵀ σ̂``                    the network's estimate of ``f(x) = M̄ ν̇_c + C(ν) ν_c + F(ν)``
                                    (eq. (45))
    ``Ẑ = diag(Ŵ, V̂)``, ``‖Ẑ‖_F``   all weights, Frobenius norm; ``Z_M`` a bound on the ideal ones
    ``K4 = k4 I``                   velocity gain [N s/m, N m s/rad]: it multiplies ``e_c``
                                    directly, without ``M̄`` (the network knows no mass)
    ``F = f I, G = g I, κ``         learning rates [1/s] and the e-modification gain
    ``K_z``                         robustifying gain
    ``B̄``                           input matrix ``(1/r)[[1, 1], [b, −b]]``; ``τ = B̄⁻¹ τ̄`` is
                                    :func:`nh_envs.dynamics.rigid.wheel_torques`

Law (per env; batched over envs with stacked matrix products)::

    τ̄ = Ŵᵀ σ(V̂ᵀ x) + K4 e_c − γ,   γ = −K_z (‖Ẑ‖_F + Z_M) e_c          (eqs. (50), (52))
    τ  = B̄⁻¹ τ̄                                                         (eq. (12), τ̄ = B̄ τ)
    dŴ/dt = F σ̂ e_cᵀ − F σ̂' V̂ᵀ x e_cᵀ − κ F ‖e_c‖ Ŵ                     (eq. (53a))
    dV̂/dt = G x (σ̂'ᵀ Ŵ e_c)ᵀ − κ G ‖e_c‖ V̂                             (eq. (53b))
    Ŵ ← Π(Ŵ),  V̂ ← Π(V̂),   Π(A) = A min(1, Z_B/‖A‖_F)                 (projection, below)

The weights are integrated by explicit Euler at the control period, after the torque of the step is
computed from the current weights, then projected. ``Ŵ(0) = 0`` (no off-line learning); ``V̂(0)``
is drawn ``N(0, σ_V²)`` from the baseline's ``seed`` (with ``V̂(0) = 0`` too, every hidden unit
would stay identical forever: ``docs/controllers.md`` §3). Each env of a batch has its own weights;
an episode start redraws that env's weights from the same seed (same start, same run).

Weight bound ``Z_B`` (*chosen*; the discrete-time counterpart of the boundedness of Fierro & Lewis
(1997), §4.3). In continuous time the e-modification terms ``−κ F ‖e_c‖ Ŵ``, ``−κ G ‖e_c‖ V̂`` keep
the weights bounded (uniformly ultimately bounded, Fierro & Lewis's ref. 24). Explicit Euler at the
control period loses that when the errors are large: each update is a gradient step of size
``∝ dt g ‖x‖ ‖e_c‖``, and the decay alone over-corrects once ``κ f ‖e_c‖ dt > 2`` (``‖e_c‖ > 100``
at the §5.2 gains and dt = 0.02 s). On a low-grip flexible plant the robot slides, ``ν̇_c`` (in
``x``) and ``e_c`` reach tens, the steps overshoot and the weights grow geometrically to overflow
(``‖V̂‖_F`` from 6 to 800 in 8 steps, past 1e86 within 20 s). So after each update each weight
matrix is projected radially onto the ball ``‖·‖_F ≤ Z_B`` (the standard parameter projection of
adaptive control, e.g. P. Ioannou and J. Sun, *Robust Adaptive Control*, 1996): with ``F = f I``,
``G = g I`` it is the projection in the metric of the Lyapunov function's weight terms
``tr(W̃ᵀF⁻¹W̃)``, ``tr(ṼᵀG⁻¹Ṽ)``, so whenever the ideal weights lie in the ball (``Z_M ≤ Z_B``,
enforced) it never moves the estimates away from them. ``Z_B = 100``: about twice the largest
block norm the paper experiments reach (``‖V̂‖_F`` 52 on ``FierroLewis1997Parking-v0``, 50 on
``FierroLewis1997Vertical-v0``, 34 on ``FierroLewis1997Line-v0``;
``tests/test_baselines_robust.py``), so it never binds there and their numbers are those of the
unprojected law; it also caps the robustifying gain at ``K_z (√2 Z_B + Z_M) ≈ 200``, inside the
explicit-Euler limit below. ``weight_bound=math.inf`` turns the projection off.

Model knowledge: **none** except ``B̄`` (the nominal wheel radius ``r`` and half track ``b``,
needed to turn the generalised force ``τ̄`` into wheel torques). Mass, inertia, centre-of-mass
offset and friction are learned online; the disturbance is fought by ``K4`` and ``γ``.

Gains: Fierro & Lewis (1997), §5.2 gives ``k = (10, 5, 4)``, ``K4 = diag(25, 25)``, ``Nh = 10``,
sigmoid, ``F = G = diag(10, 10)``, ``κ = 0.1``. ``K_z`` and ``Z_M`` are not given (*chosen* once,
for every experiment): ``Z_M = 20``, the order of the weight norm the tuning reaches on the
Fierro-Lewis line (``tests/test_baselines_fierro.py::test_nn_weights_stay_bounded``: ‖Ẑ‖_F peaks
near 38 and ends near 11), and ``K_z = 1.25``, so that the robustifying gain ``K_z (‖Ẑ‖_F + Z_M)``
starts at ≈ 28 with ``‖V̂(0)‖_F ≈ 0.3 √70 ≈ 2.5`` (``docs/controllers.md`` §3: a plain
``γ = −25 e_c`` gives the paper's ordering with margin) and grows only with the weights, staying far
below the explicit-Euler limit of the velocity loop at dt = 0.02 s (``dt (k4 + gain) / M̄₂₂ < 2``,
i.e. a gain below ≈ 475 for ``fierro_lewis``). ``σ_V = 0.3`` (``docs/controllers.md`` §3).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from nh_envs.dynamics.rigid import wheel_torques
from nh_envs.validation import integer, real, real_fields

from .backstepping import command_and_rate
from .base import Baseline, register_baseline
from .kanayama import KanayamaGains
from .measurement import read_measurement, torque_rows

__all__ = [
    "NNGains",
    "check_nn_gains",
    "N_INPUTS",
    "network_inputs",
    "initial_weights",
    "nn_forward",
    "nn_weight_rates",
    "project_weights",
    "nn_control",
    "nn_backstepping_law",
    "NNBackstepping",
]

#: network inputs: the threshold's constant 1 and x = [ν, ν_c, ν̇_c] (eq. (46))
N_INPUTS = 7


@dataclass(frozen=True, slots=True)
class NNGains(KanayamaGains):
    """Fierro & Lewis (1997), §5.2 values; ``kz``, ``z_m``, ``v_init_std`` and ``weight_bound``
    chosen (module docstring)."""

    k4: float = 25.0  # K4 = k4 I, velocity gain on e_c [N s/m and N m s/rad]
    n_hidden: int = 10  # Nh, hidden sigmoid units
    f_rate: float = 10.0  # F = f I, learning rate of Ŵ [1/s]
    g_rate: float = 10.0  # G = g I, learning rate of V̂ [1/s]
    kappa: float = 0.1  # κ, e-modification gain [s/m]
    kz: float = 1.25  # K_z, robustifying gain (chosen)
    z_m: float = 20.0  # Z_M, bound on the ideal weights ‖Z‖_F (chosen)
    v_init_std: float = 0.3  # σ_V of V̂(0) ~ N(0, σ_V²) (docs/controllers.md §3)
    weight_bound: float = 100.0  # Z_B: projection bound on ‖Ŵ‖_F and on ‖V̂‖_F (chosen); inf: off

    def __post_init__(self) -> None:
        check_nn_gains(self)


def check_nn_gains(g: NNGains, skip: tuple[str, ...] = ()) -> None:
    """Validate the fields of :class:`NNGains` (of ``g``, maybe a subclass): every gain a finite
    number > 0, ``n_hidden`` an integer >= 1, ``weight_bound`` > 0 (may be ``inf``) and >= ``z_m``
    (the projection ball must contain the ideal weights, module docstring)."""
    o = type(g).__name__
    real_fields(g, positive_only=True, optional=False, skip=("n_hidden", "weight_bound", *skip))
    integer(f"{o}.n_hidden", g.n_hidden, lo=1)
    bound = real(f"{o}.weight_bound", g.weight_bound, lo=0.0, lo_open=True, finite=False)
    if bound < g.z_m:
        raise ValueError(
            f"{o}.weight_bound must be >= {o}.z_m = {g.z_m!r} (the projection ball must contain "
            f"the ideal weights), got {g.weight_bound!r}"
        )


def network_inputs(v: Any, w: Any, vc: Any, wc: Any, dvc: Any, dwc: Any) -> np.ndarray:
    """``x = [1, v, ω, v_c, ω_c, v̇_c, ω̇_c]`` rows ``(n, 7)`` (eq. (46) plus the threshold 1).

    Floats (one env) or ``(n,)`` arrays.
    """
    return np.array([1.0 + 0.0 * v, v, w, vc, wc, dvc, dwc], dtype=float).T.reshape(-1, N_INPUTS)


def initial_weights(n: int, g: NNGains, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """``Ŵ(0) = 0`` ``(n, Nh+1, 2)`` and ``V̂(0) ~ N(0, σ_V²)`` ``(n, 7, Nh)``."""
    w0 = np.zeros((n, g.n_hidden + 1, 2))
    v0 = rng.normal(0.0, g.v_init_std, size=(n, N_INPUTS, g.n_hidden))
    return w0, v0


def nn_forward(
    x: np.ndarray, wh: np.ndarray, vh: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``f̂ = Ŵᵀ σ̂`` ``(n, 2)``, the hidden sigmoid ``s = σ(V̂ᵀx)`` and ``V̂ᵀx`` ``(n, Nh)``
    (Fierro & Lewis (1997), eqs. (37), (39); batched matrix products over the envs)."""
    z = (x[:, None, :] @ vh)[:, 0, :]  # V̂ᵀ x
    s = 0.5 + 0.5 * np.tanh(0.5 * z)  # σ(z) = 1/(1 + e^−z), overflow-free
    f_hat = wh[:, 0, :] + (s[:, None, :] @ wh[:, 1:, :])[:, 0, :]
    return f_hat, s, z


def nn_weight_rates(
    x: np.ndarray,
    s: np.ndarray,
    z: np.ndarray,
    ec: np.ndarray,
    wh: np.ndarray,
    vh: np.ndarray,
    g: NNGains,
) -> tuple[np.ndarray, np.ndarray]:
    """``(dŴ/dt, dV̂/dt)`` of Fierro & Lewis (1997), eqs. (53a)-(53b), batched (``s = σ(z)``,
    ``z = V̂ᵀx``).

    With ``σ̂ = [1, s]`` and ``σ̂' = [0; diag(s(1−s))]``: ``σ̂' V̂ᵀx = [0, s(1−s) ⊙ z]`` and
    ``σ̂'ᵀ Ŵ e_c = s(1−s) ⊙ (Ŵ[1:] e_c)``.
    """
    ds = s * (1.0 - s)
    decay = (g.kappa * np.hypot(ec[:, 0], ec[:, 1]))[:, None, None]  # κ ‖e_c‖
    hidden = np.concatenate([np.ones((s.shape[0], 1)), s - ds * z], axis=-1)  # σ̂ − σ̂'V̂ᵀx
    dw = g.f_rate * (hidden[:, :, None] * ec[:, None, :] - decay * wh)
    back = ds * (wh[:, 1:, :] @ ec[:, :, None])[:, :, 0]  # σ̂'ᵀ Ŵ e_c
    dv = g.g_rate * (x[:, :, None] * back[:, None, :] - decay * vh)
    return dw, dv


def project_weights(a: np.ndarray, bound: float) -> np.ndarray:
    """``Π(A) = A min(1, Z_B/‖A‖_F)`` per env (``a`` is ``(n, ·, ·)``; module docstring).

    Rows inside the ball are returned bit for bit.
    """
    norm = np.sqrt((a * a).sum(axis=(1, 2)))
    out = norm > bound
    if not out.any():
        return a
    scale = np.where(out, bound / np.where(out, norm, 1.0), 1.0)
    return np.where(out[:, None, None], a * scale[:, None, None], a)


def nn_control(
    x: np.ndarray, ec: np.ndarray, wh: np.ndarray, vh: np.ndarray, g: NNGains, dt: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One control step: ``τ̄`` ``(n, 2)`` (eqs. (50), (52)) and the Euler-updated, projected
    weights."""
    f_hat, s, z = nn_forward(x, wh, vh)
    z_norm = np.sqrt((wh * wh).sum(axis=(1, 2)) + (vh * vh).sum(axis=(1, 2)))  # ‖Ẑ‖_F
    gamma = -g.kz * (z_norm + g.z_m)[:, None] * ec
    tau_bar = f_hat + g.k4 * ec - gamma
    dw, dv = nn_weight_rates(x, s, z, ec, wh, vh, g)
    bound = g.weight_bound
    return tau_bar, project_weights(wh + dt * dw, bound), project_weights(vh + dt * dv, bound)


def nn_backstepping_law(
    v: Any,
    w: Any,
    vc: Any,
    wc: Any,
    dvc: Any,
    dwc: Any,
    wh: np.ndarray,
    vh: np.ndarray,
    g: NNGains,
    p: Any,
    dt: float,
) -> tuple[Any, Any, np.ndarray, np.ndarray]:
    """``(τR, τL, Ŵ, V̂)``: the torques ``τ = B̄⁻¹ τ̄`` (eq. (12); ``B̄`` from the robot ``p``,
    the only model the NN uses) and the Euler-updated weights of one control step."""
    x = network_inputs(v, w, vc, wc, dvc, dwc)
    ec = torque_rows(vc - v, wc - w)  # e_c = ν_c − ν, rows (n, 2)
    tau_bar, wh, vh = nn_control(x, ec, wh, vh, g, dt)
    tau_r, tau_l = wheel_torques(tau_bar[:, 0], tau_bar[:, 1], p)
    return tau_r, tau_l, wh, vh


@register_baseline("nn_backstepping")
class NNBackstepping(Baseline):
    """Fierro & Lewis (1997), §4.3 NN backstepping: online-learned ``f̂`` + ``K4 e_c`` +
    robustifying term.

    Internal state per env: ``W`` ``(n, Nh+1, 2)`` and ``V`` ``(n, 7, Nh)``.
    """

    tasks = ("tracking",)
    Gains = NNGains

    def initial_state(self, n: int) -> dict[str, np.ndarray]:
        wh, vh = initial_weights(n, self.gains, np.random.default_rng(self.seed))
        return {"W": wh, "V": vh}

    def act(self, obs: np.ndarray, st: dict[str, np.ndarray]) -> np.ndarray:
        z = read_measurement(self, obs)
        vc, wc, dvc, dwc = command_and_rate(z, self.gains)
        tau_r, tau_l, st["W"], st["V"] = nn_backstepping_law(
            z.v, z.w, vc, wc, dvc, dwc, st["W"], st["V"], self.gains, self.nominal, self.dt
        )
        return torque_rows(tau_r, tau_l)
