"""Helpers shared by the modules of :mod:`nh_envs.references` (private)."""

from __future__ import annotations

import math

# Set a field of a frozen (slotted) dataclass: ``_set(obj, name, value)``. A direct alias of
# the builtin (no wrapper), as the hand-written ``__init__`` of the samples is a hot path.
_set = object.__setattr__

_TWO_PI = 2.0 * math.pi
_DEFAULT_HORIZON = 60.0  # s, horizon of a reference without a duration hint
