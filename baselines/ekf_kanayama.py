"""Kanayama wheel-speed tracking with online EKF calibration of the wheel geometry (Lang 2013).

Source
    X. Lang (2013), "A trajectory tracking controller design for a nonholonomic mobile robot",
    ECE517 course report: "Kinematic Model and Controller Design" (Kanayama's law in wheel-speed
    form) and "Parameter Estimation" (EKF on ``[x, y, θ, r, b]`` with the excitation
    ``Ω = (4, 2) rad/s``). Restated in ``docs/controllers.md`` §1 and §5.

Glossary
    ``X̂ = [x̂, ŷ, θ̂, r̂, b̂]``  EKF state (:mod:`baselines.estimation`); ``r̂, b̂`` wheel radius and
                             half track [m] as currently estimated
    ``e, ν_c``               Kanayama error and velocity command (Fierro & Lewis (1997),
                             eqs. (19), (21); :mod:`baselines.kanayama`)
    ``φ̇_i,c``                wheel-speed command ``(v_c ± b̂ ω_c)/r̂`` [rad/s] (Lang (2013))
    ``K_p, K_i``             wheel-speed PI gains, placed from the nominal robot
                             (:func:`baselines.wheel_pi.pi_gains`)
    ``T_x, Ω_x``             optional open-loop excitation: wheel speeds ``Ω_x`` for the first
                             ``T_x`` seconds (the paper's (4, 2) rad/s), then tracking

Law (per control period)::

    X̂ ← EKF predict with the measured wheel speeds, then update with the measured pose
        (the predict spans the control periods since the last step: more than one after
        held measurements, :mod:`baselines.base`)
    φ̇_c = Ω_x                                  if t < T_x    (excitation)
    φ̇_c = ((v_c + b̂ ω_c)/r̂, (v_c − b̂ ω_c)/r̂)  otherwise     (wheel-speed form)
    τ_i = K_p (φ̇_i,c − φ̇_i) + K_i ∫ (φ̇_i,c − φ̇_i) dt        (anti-windup, kinematic_pi's loop)

The filter reads only the measured pose and wheel speeds (never the published ``v, ω``, which
the env derives from the wheel speeds with the *true* geometry). ``r̂, b̂`` are clamped to
``[0.5, 2] ×`` nominal before use (a safeguard against a diverging filter; inactive in the
tests). The default ``excitation_time = 0`` leaves the excitation to the reference: the
``Lang2013EKF-v0`` preset's reference is the circle whose nominal feed-forward wheel speeds are
exactly (4, 2) rad/s, so tracking it *is* the paper's excitation (``nh_envs/registration.py``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from nh_envs.validation import nonneg, pair, positive, real_fields, triple

from .base import Baseline, register_baseline
from .estimation import EKFNoise, ekf_initial, ekf_predict, ekf_update
from .measurement import read_measurement
from .wheel_pi import WheelPIGains, pi_gains, pi_step, wheel_pi_law

__all__ = ["EkfKanayamaGains", "EstimatedGeometry", "ekf_kanayama_step", "EkfKanayama"]

#: the fields :class:`~baselines.estimation.EKFNoise` validates
_NOISE_FIELDS = ("sigma_pose", "sigma_wheel", "q_xy", "q_theta", "prior_rel")


@dataclass(frozen=True, slots=True)
class EkfKanayamaGains(WheelPIGains):
    """Kanayama + wheel PI gains (those of ``kinematic_pi``), the EKF noise levels (as
    :class:`baselines.estimation.EKFNoise`) and the optional excitation phase."""

    sigma_pose: tuple[float, float, float] = (0.01, 0.01, 0.01)  # R of the EKF [m, m, rad]
    sigma_wheel: float = 0.05  # σ_Ω of the EKF [rad/s]
    q_xy: float = 1e-3  # [m/√s]
    q_theta: float = 1e-3  # [rad/√s]
    prior_rel: float = 0.2  # prior σ of r, b relative to nominal [-]
    excitation_time: float = 0.0  # T_x: open-loop excitation length [s] (0: none)
    excitation_speeds: tuple[float, float] = (4.0, 2.0)  # Ω_x [rad/s] (Lang (2013))

    def __post_init__(self) -> None:
        o = "EkfKanayamaGains"
        own = ("excitation_time", "excitation_speeds", *_NOISE_FIELDS)
        real_fields(self, positive_only=True, optional=False, skip=("kp", "ki", *own))
        real_fields(self, positive_only=True, skip=("k1", "k2", "k3", "bandwidth", "damping", *own))
        nonneg(f"{o}.excitation_time", self.excitation_time, unit="s")
        speeds = pair(f"{o}.excitation_speeds", self.excitation_speeds)
        object.__setattr__(self, "excitation_speeds", speeds)
        # the EKF fields, named here (EKFNoise checks them again, under its own name)
        sigma = triple(f"{o}.sigma_pose", self.sigma_pose, lo=0.0, lo_open=True)
        object.__setattr__(self, "sigma_pose", sigma)
        nonneg(f"{o}.sigma_wheel", self.sigma_wheel, unit="rad/s")
        nonneg(f"{o}.q_xy", self.q_xy, unit="m/√s")
        nonneg(f"{o}.q_theta", self.q_theta, unit="rad/√s")
        positive(f"{o}.prior_rel", self.prior_rel)
        self.noise()

    def noise(self) -> EKFNoise:
        """The filter's :class:`~baselines.estimation.EKFNoise` (q_r = q_b = 0: constant r, b)."""
        return EKFNoise(
            sigma_pose=self.sigma_pose,
            sigma_wheel=self.sigma_wheel,
            q_xy=self.q_xy,
            q_theta=self.q_theta,
            prior_rel=self.prior_rel,
        )


class EstimatedGeometry(NamedTuple):
    """The wheel geometry the filter currently believes, in the place of the robot for
    :func:`nh_envs.dynamics.rigid.wheel_speeds` (``(n,)`` arrays)."""

    wheel_radius: np.ndarray  # r̂ [m]
    half_track: np.ndarray  # b̂ [m]


def ekf_kanayama_step(b: EkfKanayama, obs: np.ndarray, st: dict[str, np.ndarray]) -> np.ndarray:
    """One control period of the module docstring's law; updates ``st`` in place."""
    z = read_measurement(b, obs)
    g, nom = b.gains, b.nominal
    pose = np.column_stack([z.x, z.y, z.theta])
    om = np.column_stack([z.om_r, z.om_l])
    fresh = st["started"] == 0
    if np.any(fresh):
        x0, p0 = ekf_initial(pose[fresh], nom.wheel_radius, nom.half_track, b.noise)
        st["x"][fresh], st["P"][fresh] = x0, p0
        st["prev"][fresh] = om[fresh]
    old = ~fresh
    periods = b.periods if b.periods.shape == fresh.shape else np.ones(fresh.shape)
    for k in np.unique(periods[old]):  # k = 1 unless measurements were held (base module)
        # predict over the k periods since the last step with the wheel speeds averaged over
        # them (trapezoid)
        rows = old & (periods == k)
        avg = 0.5 * (st["prev"][rows] + om[rows])
        h = b.dt if k == 1.0 else b.dt * float(k)
        st["x"][rows], st["P"][rows] = ekf_predict(
            st["x"][rows], st["P"][rows], avg[:, 0], avg[:, 1], h, b.noise
        )
    st["x"], st["P"] = ekf_update(st["x"], st["P"], pose, b.noise)
    st["prev"] = om
    st["started"][:] = 1
    estimated = EstimatedGeometry(
        np.clip(st["x"][:, 3], 0.5 * nom.wheel_radius, 2.0 * nom.wheel_radius),
        np.clip(st["x"][:, 4], 0.5 * nom.half_track, 2.0 * nom.half_track),
    )
    tau, integ = wheel_pi_law(z, st["integral"], g, estimated, b.kp, b.ki, b.dt, nom.torque_limit)
    excite = z.t < g.excitation_time - 1e-9
    if np.any(excite):
        err = np.asarray(g.excitation_speeds)[None, :] - om[excite]
        tau_x, integ_x = pi_step(err, st["integral"][excite], b.kp, b.ki, b.dt, nom.torque_limit)
        tau[excite], integ[excite] = tau_x, integ_x
    st["integral"] = integ
    return tau


@register_baseline("ekf_kanayama")
class EkfKanayama(Baseline):
    """Lang (2013): Kanayama's wheel-speed law + wheel PI loop with ``r̂, b̂`` from an online EKF.

    Internal state per env: the filter ``x`` ``(n, 5)``, ``P`` ``(n, 5, 5)``, the previous
    wheel speeds, the PI integrals and a started flag. ``estimates()`` returns the current
    ``(r̂, b̂)`` per env.
    """

    tasks = ("tracking",)
    Gains = EkfKanayamaGains

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.kp, self.ki = pi_gains(self.gains, self.nominal)
        self.noise = self.gains.noise()

    def initial_state(self, n: int) -> dict[str, np.ndarray]:
        return {
            "x": np.zeros((n, 5)),
            "P": np.zeros((n, 5, 5)),
            "prev": np.zeros((n, 2)),
            "started": np.zeros(n),
            "integral": np.zeros((n, 2)),
        }

    def estimates(self) -> np.ndarray:
        """``(n, 2)``: the current ``(r̂, b̂)`` [m] of each env (nominal before the first step)."""
        if self._state is None:
            return np.array([[self.nominal.wheel_radius, self.nominal.half_track]])
        return self._state["x"][:, 3:5].copy()

    def act(self, obs: np.ndarray, st: dict[str, np.ndarray]) -> np.ndarray:
        return ekf_kanayama_step(self, obs, st)
