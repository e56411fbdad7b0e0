"""Control-quality metrics of one episode, as pure functions on arrays (docs/benchmarks.md table).

The one place these metrics are defined; :mod:`nh_envs.evaluation` records the time series and
calls :func:`episode_metrics`. An episode of ``K`` control steps gives ``K + 1`` samples at
``t_k = k dt`` (``k = 0`` is the state after ``reset``): errors, velocities and slip are read at
every sample, torques are the ``K`` torques applied over the steps (``torque[k]`` is the torque
held over ``(t_{k-1}, t_k]``; ``torque[0]`` is unused).

========================  =====================================================================
metric                    definition
========================  =====================================================================
``rmse_pos``              RMS of the position error ``‖p − p_r‖`` over the episode [m]
``rmse_pos_ss``           the same over the last 25 % of the episode (``t ≥ 0.75 T``) [m]
``max_pos``               peak position error after the first 20 % (``t ≥ 0.2 T``) [m]
``rmse_heading``          RMS of the wrapped heading error [rad]
``rmse_vel``              RMS of ``‖ν − ν_r‖``, ``ν = (v, ω)`` (true) [mixed m/s, rad/s]
``effort``                ``∫ ‖τ‖² dt / T`` [N² m²]
``saturation``            fraction of steps with a wheel at its torque limit
``torque_rate``           RMS of ``‖τ_k − τ_{k−1}‖`` over consecutive applied torques [N m]
``peak_slip``             ``max |slip_w|``, the lateral slip speed (flexible plant) [m/s]
``success``               final position error < 0.05 m and heading error < 0.1 rad, not failed
``progress``              ``Σ v / Σ v_r``: the distance driven over the distance the reference
                          asks for (forward speeds, samples after reset; 1 where it asks for
                          none, as in parking)
``failed``                the episode terminated early (lost, numerical failure, collision)
``step_cost_us``          the policy's own compute per control step [µs]
========================  =====================================================================

``T`` is the episode's own length (``t_K``), so a failed episode keeps metrics of what it ran.
Path following uses ``|d|`` and ``α`` (the env's ``position_error`` / ``heading_error``), parking
the error to the target pose.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

#: the per-episode metrics that are functions of this module, in table order
_METRIC_FUNCTIONS: tuple[str, ...] = (
    "rmse_pos",
    "rmse_pos_ss",
    "max_pos",
    "rmse_heading",
    "rmse_vel",
    "effort",
    "saturation",
    "torque_rate",
    "peak_slip",
    "success",
    "progress",
)
#: every per-episode metric, in table order
METRICS: tuple[str, ...] = (*_METRIC_FUNCTIONS, "failed", "step_cost_us")

__all__ = [
    "METRICS",
    "HEADLINE",
    "LOWER_IS_BETTER",
    "SUCCESS_POSITION",
    "SUCCESS_HEADING",
    "STEADY_STATE_FRACTION",
    "TRANSIENT_FRACTION",
    "rms",
    *_METRIC_FUNCTIONS,
    "episode_metrics",
    "bootstrap_ci",
]
#: the ranking metric of the leaderboard
HEADLINE = "rmse_pos_ss"
#: metrics where smaller is better (all but ``success`` and ``progress``)
LOWER_IS_BETTER = frozenset(METRICS) - {"success", "progress"}
SUCCESS_POSITION = 0.05  # [m]
SUCCESS_HEADING = 0.1  # [rad]
STEADY_STATE_FRACTION = 0.25  # the last quarter of the episode
TRANSIENT_FRACTION = 0.2  # max_pos ignores the first fifth
_SATURATION_TOL = 1e-6  # relative: |τ| ≥ (1 − tol) τ_max counts as saturated


def _vec(x: Any, name: str) -> np.ndarray:
    a = np.asarray(x, dtype=float).reshape(-1)
    if a.size == 0:
        raise ValueError(f"{name} must have at least one sample")
    return a


def rms(x: Any) -> float:
    """Root mean square of a 1-D array (NaN for an empty one)."""
    a = np.asarray(x, dtype=float).reshape(-1)
    return float(np.sqrt(np.mean(a * a))) if a.size else math.nan


def _window(time: np.ndarray, start_fraction: float) -> np.ndarray:
    """Mask of the samples with ``t ≥ t0 + fraction (t_K − t0)`` (never empty)."""
    t0, t1 = float(time[0]), float(time[-1])
    mask = time >= t0 + start_fraction * (t1 - t0) - 1e-12
    if not mask.any():
        mask[-1] = True
    return mask


def rmse_pos(pos_err: Any) -> float:
    """RMS of the position error over the whole episode [m]."""
    return rms(_vec(pos_err, "pos_err"))


def rmse_pos_ss(time: Any, pos_err: Any, fraction: float = STEADY_STATE_FRACTION) -> float:
    """RMS of the position error over the last ``fraction`` of the episode [m]."""
    t, e = _vec(time, "time"), _vec(pos_err, "pos_err")
    return rms(e[_window(t, 1.0 - fraction)])


def max_pos(time: Any, pos_err: Any, skip: float = TRANSIENT_FRACTION) -> float:
    """Peak position error after the first ``skip`` fraction of the episode [m]."""
    t, e = _vec(time, "time"), _vec(pos_err, "pos_err")
    return float(np.max(np.abs(e[_window(t, skip)])))


def rmse_heading(heading_err: Any) -> float:
    """RMS of the wrapped heading error [rad] (wrapped to (−π, π] here as well)."""
    e = _vec(heading_err, "heading_err")
    return rms(math.pi - np.mod(math.pi - e, 2.0 * math.pi))


def rmse_vel(velocity: Any, ref_velocity: Any) -> float:
    """RMS of ``‖ν − ν_r‖`` with ``ν = (v, ω)`` rows ``(K + 1, 2)``."""
    d = np.asarray(velocity, dtype=float) - np.asarray(ref_velocity, dtype=float)
    return rms(np.linalg.norm(d.reshape(len(d), -1), axis=1))


def effort(torque: Any) -> float:
    """``∫ ‖τ‖² dt / T`` over the applied torques ``(K, 2)``, held over equal steps: the mean of
    ``‖τ_k‖²`` [N² m²]."""
    tau = np.asarray(torque, dtype=float).reshape(-1, 2)
    if len(tau) == 0:
        return 0.0
    return float(np.mean(np.sum(tau * tau, axis=1)))  # Σ ‖τ_k‖² dt / (K dt)


def saturation(torque: Any, limit: float) -> float:
    """Fraction of the steps ``(K, 2)`` where a wheel's torque is at ``±limit``."""
    tau = np.asarray(torque, dtype=float).reshape(-1, 2)
    if len(tau) == 0:
        return 0.0
    at = np.abs(tau) >= (1.0 - _SATURATION_TOL) * float(limit)
    return float(np.mean(np.any(at, axis=1)))


def torque_rate(torque: Any) -> float:
    """RMS of ``‖τ_k − τ_{k−1}‖`` over consecutive applied torques ``(K, 2)`` [N m]."""
    tau = np.asarray(torque, dtype=float).reshape(-1, 2)
    if len(tau) < 2:
        return 0.0
    return rms(np.linalg.norm(np.diff(tau, axis=0), axis=1))


def peak_slip(slip_w: Any) -> float:
    """``max |slip_w|``, the peak lateral slip speed [m/s] (0 on the rigid plant)."""
    return float(np.max(np.abs(_vec(slip_w, "slip_w"))))


def success(final_pos_err: float, final_heading_err: float, failed: bool = False) -> bool:
    """Final position error < 0.05 m and |heading error| < 0.1 rad, and not failed."""
    h = abs(math.remainder(float(final_heading_err), 2.0 * math.pi))
    return (not failed) and float(final_pos_err) < SUCCESS_POSITION and h < SUCCESS_HEADING


def progress(velocity: Any, ref_velocity: Any) -> float:
    """``Σ_k v_k / Σ_k v_r,k`` over the samples after reset (``k ≥ 1``): the distance the robot
    drove over the distance its reference asks for, from the forward speeds; 1 when the
    reference asks for none (the mean ``v_r`` below 1 µm/s, as in parking). A
    path follower's position error is the cross-track distance, which a robot that stays at
    the start keeps small: the protocol reads this ratio to tell (docs/benchmarks.md)."""
    v = np.asarray(velocity, dtype=float)[1:, 0]
    vr = np.asarray(ref_velocity, dtype=float)[1:, 0]
    asked = float(np.sum(vr))
    if not abs(asked) > 1e-6 * max(len(vr), 1):
        return 1.0
    return float(np.sum(v)) / asked


def episode_metrics(
    series: Mapping[str, np.ndarray],
    *,
    torque_limit: float,
    failed: bool,
    step_cost_us: float,
) -> dict[str, float]:
    """Every metric of :data:`METRICS` from an episode's time series.

    ``series`` holds ``time (K+1,)``, ``pos_err (K+1,)``, ``heading_err (K+1,)``,
    ``velocity (K+1, 2)``, ``ref_velocity (K+1, 2)``, ``torque (K+1, 2)`` (row 0 unused) and
    ``slip (K+1, 3)`` = ``(slip_w, slip_R, slip_L)``.
    """
    t = series["time"]
    e = series["pos_err"]
    h = series["heading_err"]
    tau = np.asarray(series["torque"], dtype=float)[1:]
    return {
        "rmse_pos": rmse_pos(e),
        "rmse_pos_ss": rmse_pos_ss(t, e),
        "max_pos": max_pos(t, e),
        "rmse_heading": rmse_heading(h),
        "rmse_vel": rmse_vel(series["velocity"], series["ref_velocity"]),
        "effort": effort(tau),
        "saturation": saturation(tau, torque_limit),
        "torque_rate": torque_rate(tau),
        "peak_slip": peak_slip(np.asarray(series["slip"], dtype=float)[:, 0]),
        "success": float(success(float(e[-1]), float(h[-1]), failed)),
        "progress": progress(series["velocity"], series["ref_velocity"]),
        "failed": float(bool(failed)),
        "step_cost_us": float(step_cost_us),
    }


def bootstrap_ci(
    values: Sequence[float] | np.ndarray,
    *,
    confidence: float = 0.95,
    n_boot: int = 2000,
    seed: int = 0,
) -> tuple[float, float, float]:
    """``(mean, lo, hi)``: the mean and its percentile-bootstrap interval (seeded, so repeatable).

    Non-finite values are dropped; an empty input gives NaNs; one value gives a zero-width
    interval.
    """
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must be in (0, 1), got {confidence!r}")
    a = np.asarray(values, dtype=float).reshape(-1)
    a = a[np.isfinite(a)]
    if a.size == 0:
        return math.nan, math.nan, math.nan
    mean = float(np.mean(a))
    if a.size == 1:
        return mean, mean, mean
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, a.size, size=(n_boot, a.size))
    means = np.mean(a[idx], axis=1)
    q = (1.0 - confidence) / 2.0
    lo, hi = np.quantile(means, [q, 1.0 - q])
    return mean, float(lo), float(hi)
