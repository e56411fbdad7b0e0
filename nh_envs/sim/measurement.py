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

    __slots__ = ("_arrays", "_items", "extras", "names", "size")

    def __init__(self, extras: Sequence[str] = ()) -> None:
        self.extras: tuple[str, ...] = tuple(extras)
        self.names: tuple[str, ...] = (*MEASUREMENT_NAMES, *self.extras)
        self.size = len(self.names)
        base = len(MEASUREMENT_NAMES)
        groups = [
            *((key, a, b, None) for key, a, b in _GROUPS),
            *((key, a, b, "reference") for key, a, b in _REFERENCE),
            (*_SLIP, None),
            *((name, base + j, base + j + 1, None) for j, name in enumerate(self.extras)),
        ]
        # one vector (a sequence of floats): C-level getters, a width-1 entry is a scalar
        self._items = tuple(
            (key, parent, itemgetter(*range(a, b)) if b > a + 1 else itemgetter(a))
            for key, a, b, parent in groups
        )
        # a batch (an (N, d) array): column slices, a width-1 entry is an (N,) column
        self._arrays = tuple(
            (key, parent, slice(a, b) if b > a + 1 else a) for key, a, b, parent in groups
        )

    def info(self, values: Any) -> dict[str, Any]:
        """``info["measurement"]`` from one vector (a sequence of floats: scalars and tuples)
        or from a batch (an ``(N, d)`` array: ``(N,)`` and ``(N, k)`` arrays)."""
        out: dict[str, Any] = {}
        ref: dict[str, Any] = {}
        if isinstance(values, np.ndarray) and values.ndim == 2:
            for key, parent, sl in self._arrays:
                if parent is None:
                    out[key] = values[:, sl]
                else:
                    out.setdefault(parent, ref)  # "reference" keeps its place in the dict
                    ref[key] = values[:, sl]
        else:
            for key, parent, get in self._items:
                if parent is None:
                    out[key] = get(values)
                else:
                    out.setdefault(parent, ref)
                    ref[key] = get(values)
        return out
