"""Decoding of the ``"measurement"`` observation for the tracking laws.

Every tracking controller reads the same fields of the env's measurement (``docs/models.md``,
"Measurement"): time, pose, body and wheel velocities, and the reference with its rates. They are
decoded once per step into :class:`Measured`. One row gives floats, so the laws run their
formulas with ``m = math`` (the single env's scalar fast path); several rows give ``(n,)``
arrays and ``m = numpy``. :func:`lib` picks the library, :func:`torque_rows` packs per-wheel
torques back into the ``(n, 2)`` rows a :class:`~baselines.base.Baseline` returns.

Glossary
    ``q = (x, y, θ)``      measured pose of the axle midpoint [m, m, rad]
    ``ν = (v, ω)``         measured body velocities [m/s, rad/s]
    ``φ̇_R, φ̇_L``           measured wheel spin rates [rad/s]
    ``q_r, ν_r``           reference pose and velocities ``(v_r, ω_r)``; ``v̇_r, ω̇_r`` their rates
"""

from __future__ import annotations

import math
from types import ModuleType
from typing import Any, NamedTuple

import numpy as np

from nh_envs.sim.measurement import MEASUREMENT_NAMES, MeasurementLayout

from .base import Baseline

__all__ = ["Measured", "read_measurement", "lib", "torque_rows"]


class Measured(NamedTuple):
    """The fields of the ``"measurement"`` observation the tracking laws read.

    Each field is a ``(n,)`` array, or a float when the batch has one row.
    """

    t: Any  # time [s]
    x: Any  # [m]
    y: Any  # [m]
    theta: Any  # [rad]
    v: Any  # [m/s]
    w: Any  # ω [rad/s]
    om_r: Any  # φ̇_R [rad/s]
    om_l: Any  # φ̇_L [rad/s]
    xr: Any  # [m]
    yr: Any  # [m]
    thr: Any  # [rad]
    vr: Any  # [m/s]
    wr: Any  # [rad/s]
    dvr: Any  # [m/s²]
    dwr: Any  # [rad/s²]


# the measurement's field names grouped as in info["measurement"] (the core's layout, applied
# to the names themselves): "pose" -> ("x", "y", "theta"), "reference" -> {"pose": ...} ...
_NAMES = MeasurementLayout().info(MEASUREMENT_NAMES)
_REF = _NAMES["reference"]
#: the fields :class:`Measured` holds, in its order
_FIELDS: tuple[str, ...] = (
    _NAMES["time"],
    *_NAMES["pose"],
    *_NAMES["velocity"],
    *_NAMES["wheel_speeds"],
    *_REF["pose"],
    *_REF["velocity"],
    *_REF["acceleration"],
)


def read_measurement(b: Baseline, obs: np.ndarray) -> Measured:
    """Decode a batched measurement observation ``(n, d)`` into :class:`Measured`.

    One row gives floats (scalar fast path), several rows ``(n,)`` arrays.
    """
    idx = b.__dict__.get("_measured_idx")
    if idx is None:
        for name in _FIELDS:
            b.col(obs[:1], name)  # a clear KeyError for a field the env does not publish
        idx = np.array([b._index[name] for name in _FIELDS])
        b.__dict__["_measured_idx"] = idx
    if obs.shape[0] == 1:
        return Measured(*obs[0, idx].tolist())
    return Measured(*obs[:, idx].T)


def lib(a: Any) -> ModuleType:
    """``math`` for floats (the scalar fast path), ``numpy`` for arrays."""
    return math if isinstance(a, float) else np


def torque_rows(tau_r: Any, tau_l: Any) -> np.ndarray:
    """Torques ``(n, 2)`` from per-wheel floats (one row) or ``(n,)`` arrays."""
    return np.array([tau_r, tau_l], dtype=float).T.reshape(-1, 2)
