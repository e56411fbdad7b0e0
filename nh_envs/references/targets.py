"""The constant target pose of the parking task, :class:`TargetPose`.

docs/models.md, section "References": a reference whose pose never moves and whose rates are
all zero, sampled like any other reference (floats with ``m = math``, arrays with
``m = numpy``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from types import ModuleType
from typing import Any, ClassVar

import numpy as np

from ..validation import real
from ._common import ANGLE_BOUND, COORD_BOUND, _set
from .base import Reference
from .sample import RefSample

__all__ = ["TargetPose"]


@dataclass(frozen=True, slots=True)
class TargetPose(Reference):
    """A constant target pose for parking; all rates are zero.

    Fierro & Lewis (1997), §4.2 and §5.2, park at the origin (the default).
    """

    name: ClassVar[str] = "target_pose"
    x: float = 0.0  # [m]
    y: float = 0.0  # [m]
    theta: float = 0.0  # [rad]

    def __post_init__(self) -> None:
        for k in ("x", "y", "theta"):
            bound = ANGLE_BOUND if k == "theta" else COORD_BOUND
            _set(self, k, real(f"TargetPose.{k}", getattr(self, k), lo=-bound, hi=bound))

    def sample(self, t: Any, m: ModuleType = math) -> RefSample:
        z = 0.0 * t
        return RefSample(self.x + z, self.y + z, self.theta + z, z, z, z, z, z)

    def position(self, t: Any, m: ModuleType = math) -> tuple[Any, Any]:
        z = 0.0 * t
        return self.x + z, self.y + z

    @property
    def duration(self) -> float | None:
        return 1.0

    @classmethod
    def _random_params(cls, rng: np.random.Generator) -> dict[str, Any]:
        return {
            "x": float(rng.uniform(-2.0, 2.0)),
            "y": float(rng.uniform(-2.0, 2.0)),
            "theta": float(rng.uniform(-math.pi, math.pi)),
        }
