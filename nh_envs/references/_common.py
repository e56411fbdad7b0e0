"""Helpers shared by the modules of :mod:`nh_envs.references` (private)."""

from __future__ import annotations

import math

# Set a field of a frozen (slotted) dataclass: ``_set(obj, name, value)``. A direct alias of
# the builtin (no wrapper), as the hand-written ``__init__`` of the samples is a hot path.
_set = object.__setattr__

_TWO_PI = 2.0 * math.pi
_DEFAULT_HORIZON = 60.0  # s, horizon of a reference without a duration hint

# The ranges of the references' parameters (closed intervals, checked by each reference with a
# message naming the field): physical, and narrow enough that no sample overflows.
LENGTH_RANGE = (1e-3, 1e6)  # radius, scale, extent, wavelength [m]
SPEED_RANGE = (1e-3, 100.0)  # speed of a reference [m/s]
PERIOD_RANGE = (1e-2, 1e7)  # lap time [s]
COORD_BOUND = 1e6  # |centre|, |start|, |x0|, |target x, y| [m]
ANGLE_BOUND = 1e6  # |heading|, |phase|, |target θ| [rad]
