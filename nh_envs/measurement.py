"""The measurement layout: one description of the "measurement" vector for both envs.

The "measurement" observation (and ``info["measurement_vector"]`` in either observation mode)
is a flat vector whose first :data:`MEASUREMENT_NAMES` fields every task shares, followed by
the task's extras (path following: ``path_s, path_d, path_alpha, path_kappa, path_dkappa``).
``info["measurement"]`` is the same data as a nested dict. :class:`MeasurementLayout` owns the
order, the names and the slices, so the single env (a list of floats) and the vector env (an
``(N, d)`` array) build the dict from the same table (docs/models.md, "Measurement").
"""

from __future__ import annotations

from collections.abc import Sequence
from operator import itemgetter
from typing import Any

import numpy as np

__all__ = ["MEASUREMENT_NAMES", "MeasurementLayout"]

#: the fields of the "measurement" observation shared by every task (then the task's extras)
MEASUREMENT_NAMES: tuple[str, ...] = (
    "time",
    "x",
    "y",
    "theta",
    "v",
    "omega",
    "wheel_speed_R",
    "wheel_speed_L",
    "wheel_angle_R",
    "wheel_angle_L",
    "torque_R",
    "torque_L",
    "ref_x",
    "ref_y",
    "ref_theta",
    "ref_v",
    "ref_omega",
    "ref_dv",
    "ref_domega",
    "ref_ddomega",
    "slip_w",
    "slip_R",
    "slip_L",
)

# info["measurement"] key -> (start, stop) in the vector; a width-1 entry is a scalar
_GROUPS: tuple[tuple[str, int, int], ...] = (
    ("time", 0, 1),
    ("pose", 1, 4),
    ("velocity", 4, 6),
    ("wheel_speeds", 6, 8),
    ("wheel_angles", 8, 10),
    ("torque", 10, 12),
)
_REFERENCE: tuple[tuple[str, int, int], ...] = (
    ("pose", 12, 15),
    ("velocity", 15, 17),
    ("acceleration", 17, 19),
    ("omega_ddot", 19, 20),
)
_SLIP = ("slip", 20, 23)


class MeasurementLayout:
    """The measurement vector of one task: its names and the nested ``info`` dict."""

    __slots__ = ("_getters", "_ref_getters", "_tail_getters", "extras", "names", "size")

    def __init__(self, extras: Sequence[str] = ()) -> None:
        self.extras: tuple[str, ...] = tuple(extras)
        self.names: tuple[str, ...] = (*MEASUREMENT_NAMES, *self.extras)
        self.size = len(self.names)
        # the single env's path: one itemgetter per key (a float, or a tuple of floats), in
        # the order of _build (the groups, the reference, the slip, the extras)
        base = len(MEASUREMENT_NAMES)
        tail = [_SLIP, *((n, base + j, base + j + 1) for j, n in enumerate(self.extras))]
        self._getters = tuple((key, itemgetter(*range(a, b))) for key, a, b in _GROUPS)
        self._ref_getters = tuple((key, itemgetter(*range(a, b))) for key, a, b in _REFERENCE)
        self._tail_getters = tuple((key, itemgetter(*range(a, b))) for key, a, b in tail)

    def info(self, values: Any) -> dict[str, Any]:
        """``info["measurement"]`` from one vector (a sequence of floats: scalars and tuples)
        or from a batch (an ``(N, d)`` array: ``(N,)`` and ``(N, k)`` arrays)."""
        if isinstance(values, np.ndarray) and values.ndim == 2:
            return self._build(values, lambda a, b: values[:, a] if b == a + 1 else values[:, a:b])
        v = values
        out: dict[str, Any] = {key: get(v) for key, get in self._getters}
        out["reference"] = {key: get(v) for key, get in self._ref_getters}
        for key, get in self._tail_getters:
            out[key] = get(v)
        return out

    def _build(self, values: Any, get: Any) -> dict[str, Any]:
        out: dict[str, Any] = {key: get(a, b) for key, a, b in _GROUPS}
        out["reference"] = {key: get(a, b) for key, a, b in _REFERENCE}
        out[_SLIP[0]] = get(_SLIP[1], _SLIP[2])
        base = len(MEASUREMENT_NAMES)
        for j, name in enumerate(self.extras):
            out[name] = get(base + j, base + j + 1)
        return out
