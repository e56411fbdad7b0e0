"""The analytic built-in curves: circle, straight lines and sinusoid.

docs/models.md, section "References". Each curve gives its position and the position's time
derivatives up to the 4th order in closed form (``_flat``), on floats with ``m = math`` or on
arrays with ``m = numpy``; :class:`~nh_envs.references.base.CurveReference` maps them to the
reference pose and velocities. Every curve has validated parameters, a ``reverse`` flag and a
seeded random variant (``Circle.random(seed)``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from types import ModuleType
from typing import Any, ClassVar

import numpy as np

from ..validation import boolean, nonneg, pair, real
from ._common import _TWO_PI, ANGLE_BOUND, COORD_BOUND, LENGTH_RANGE, SPEED_RANGE, _set
from .base import CurveReference

__all__ = ["Circle", "Line", "VerticalLine", "Sine"]


@dataclass(frozen=True, slots=True)
class Circle(CurveReference):
    """Circle of ``radius`` about ``centre`` at constant ``speed``, starting at angle ``phase``.

    ``φ(t) = phase ± (speed/radius) t`` (+ for ``ccw``), ``p = centre + radius (cos φ, sin φ)``:
    ``v_r = speed``, ``ω_r = ±speed/radius``, ``θ_r = φ ± π/2``. With ``phase = 0`` it starts
    at ``(radius, 0)`` heading π/2 (ccw). The case of Dong & Xu (2001), §IV, is
    ``Circle(radius=2, speed=2)`` (``v_r = 2``, ``ω_r = 1``).
    """

    name: ClassVar[str] = "circle"
    radius: float = 1.0  # [m]
    speed: float = 0.5  # [m/s]
    centre: tuple[float, float] = (0.0, 0.0)  # [m]
    ccw: bool = True
    phase: float = 0.0  # [rad], start angle on the circle
    reverse: bool = False
    _w: float = field(default=0.0, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        _set(
            self,
            "radius",
            real("Circle.radius", self.radius, lo=LENGTH_RANGE[0], hi=LENGTH_RANGE[1]),
        )
        _set(self, "speed", real("Circle.speed", self.speed, lo=SPEED_RANGE[0], hi=SPEED_RANGE[1]))
        _set(self, "centre", pair("Circle.centre", self.centre, lo=-COORD_BOUND, hi=COORD_BOUND))
        _set(self, "ccw", boolean("Circle.ccw", self.ccw))
        _set(self, "phase", real("Circle.phase", self.phase, lo=-ANGLE_BOUND, hi=ANGLE_BOUND))
        _set(self, "reverse", boolean("Circle.reverse", self.reverse))
        _set(self, "_w", (1.0 if self.ccw else -1.0) * self.speed / self.radius)

    @property
    def period(self) -> float:
        return _TWO_PI * self.radius / self.speed

    def position(self, t: Any, m: ModuleType = math) -> tuple[Any, Any]:
        ph = self.phase + self._w * t
        return self.centre[0] + self.radius * m.cos(ph), self.centre[1] + self.radius * m.sin(ph)

    def _flat(self, t: Any, m: ModuleType) -> tuple[Any, ...]:
        w, r = self._w, self.radius
        ph = self.phase + w * t
        c, s = m.cos(ph), m.sin(ph)
        rc, rs = r * c, r * s
        w2 = w * w
        hint = ph + (0.5 * math.pi if w > 0 else -0.5 * math.pi)
        return (
            self.centre[0] + rc,
            self.centre[1] + rs,
            -w * rs,
            -w2 * rc,
            w2 * w * rs,
            w2 * w2 * rc,
            w * rc,
            -w2 * rs,
            -w2 * w * rc,
            w2 * w2 * rs,
            hint,
        )

    @classmethod
    def _random_params(cls, rng: np.random.Generator) -> dict[str, Any]:
        return {
            "radius": float(rng.uniform(1.0, 3.0)),
            "speed": float(rng.uniform(0.2, 0.8)),
            "ccw": bool(rng.random() < 0.5),
            "phase": float(rng.uniform(0.0, _TWO_PI)),
        }


@dataclass(frozen=True, slots=True)
class Line(CurveReference):
    """Straight line from ``start`` along ``heading`` [rad] at constant ``speed``.

    ``p = start + speed t (cos h, sin h)``, ``θ_r = heading``, ``ω_r = 0``. The line of
    Fierro & Lewis (1997), §5.3, from (1, 2) with slope −26.56°, is
    ``Line(start=(1, 2), heading=math.atan(-0.5))``.
    """

    name: ClassVar[str] = "line"
    start: tuple[float, float] = (0.0, 0.0)  # [m]
    heading: float = 0.0  # [rad]
    speed: float = 0.5  # [m/s]
    reverse: bool = False
    _vx: float = field(default=0.0, init=False, repr=False, compare=False)
    _vy: float = field(default=0.0, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        _set(self, "start", pair("Line.start", self.start, lo=-COORD_BOUND, hi=COORD_BOUND))
        _set(self, "heading", real("Line.heading", self.heading, lo=-ANGLE_BOUND, hi=ANGLE_BOUND))
        _set(self, "speed", real("Line.speed", self.speed, lo=SPEED_RANGE[0], hi=SPEED_RANGE[1]))
        _set(self, "reverse", boolean("Line.reverse", self.reverse))
        _set(self, "_vx", self.speed * math.cos(self.heading))
        _set(self, "_vy", self.speed * math.sin(self.heading))

    def position(self, t: Any, m: ModuleType = math) -> tuple[Any, Any]:
        return self.start[0] + self._vx * t, self.start[1] + self._vy * t

    def _flat(self, t: Any, m: ModuleType) -> tuple[Any, ...]:
        z = 0.0 * t
        return (
            self.start[0] + self._vx * t,
            self.start[1] + self._vy * t,
            self._vx + z,
            z,
            z,
            z,
            self._vy + z,
            z,
            z,
            z,
            self.heading,
        )

    @classmethod
    def _random_params(cls, rng: np.random.Generator) -> dict[str, Any]:
        return {
            "heading": float(rng.uniform(-math.pi, math.pi)),
            "speed": float(rng.uniform(0.2, 0.8)),
        }


@dataclass(frozen=True, slots=True)
class VerticalLine(CurveReference):
    """Fierro & Lewis (1997), §5.1: ``x_r = x0``, ``y_r = speed t``, ``θ_r = 90°``.

    The reference of the ``fierro_vertical`` task.
    """

    name: ClassVar[str] = "vertical_line"
    x0: float = 1.0  # [m]
    speed: float = 0.5  # [m/s]
    reverse: bool = False

    def __post_init__(self) -> None:
        _set(self, "x0", real("VerticalLine.x0", self.x0, lo=-COORD_BOUND, hi=COORD_BOUND))
        _set(
            self,
            "speed",
            real("VerticalLine.speed", self.speed, lo=SPEED_RANGE[0], hi=SPEED_RANGE[1]),
        )
        _set(self, "reverse", boolean("VerticalLine.reverse", self.reverse))

    def position(self, t: Any, m: ModuleType = math) -> tuple[Any, Any]:
        return self.x0 + 0.0 * t, self.speed * t

    def _flat(self, t: Any, m: ModuleType) -> tuple[Any, ...]:
        z = 0.0 * t
        return (self.x0 + z, self.speed * t, z, z, z, z, self.speed + z, z, z, z, 0.5 * math.pi)

    @classmethod
    def _random_params(cls, rng: np.random.Generator) -> dict[str, Any]:
        return {"x0": float(rng.uniform(-2.0, 2.0)), "speed": float(rng.uniform(0.2, 0.8))}


@dataclass(frozen=True, slots=True)
class Sine(CurveReference):
    """A sinusoid along the axis ``heading`` from ``start``, at constant axial speed::

        ξ = speed t,   η = amplitude sin(2π ξ / wavelength),   p = start + R(heading) (ξ, η)

    The forward speed along the axis is exactly ``speed``; the path speed is
    ``speed √(1 + (A k cos)²)``, ``k = 2π/wavelength``. ``θ_r`` stays within
    ``atan(A k) < π/2`` of ``heading``.
    """

    name: ClassVar[str] = "sine"
    amplitude: float = 0.5  # [m]
    wavelength: float = 4.0  # [m]
    speed: float = 0.5  # [m/s], along the axis
    start: tuple[float, float] = (0.0, 0.0)  # [m]
    heading: float = 0.0  # [rad], of the axis
    reverse: bool = False
    _om: float = field(default=0.0, init=False, repr=False, compare=False)
    _ch: float = field(default=1.0, init=False, repr=False, compare=False)
    _sh: float = field(default=0.0, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        _set(self, "amplitude", nonneg("Sine.amplitude", self.amplitude, hi=LENGTH_RANGE[1]))
        _set(
            self,
            "wavelength",
            real("Sine.wavelength", self.wavelength, lo=LENGTH_RANGE[0], hi=LENGTH_RANGE[1]),
        )
        _set(self, "speed", real("Sine.speed", self.speed, lo=SPEED_RANGE[0], hi=SPEED_RANGE[1]))
        _set(self, "start", pair("Sine.start", self.start, lo=-COORD_BOUND, hi=COORD_BOUND))
        _set(self, "heading", real("Sine.heading", self.heading, lo=-ANGLE_BOUND, hi=ANGLE_BOUND))
        _set(self, "reverse", boolean("Sine.reverse", self.reverse))
        _set(self, "_om", _TWO_PI * self.speed / self.wavelength)
        _set(self, "_ch", math.cos(self.heading))
        _set(self, "_sh", math.sin(self.heading))

    def position(self, t: Any, m: ModuleType = math) -> tuple[Any, Any]:
        xi = self.speed * t
        eta = self.amplitude * m.sin(self._om * t)
        ch, sh = self._ch, self._sh
        return self.start[0] + ch * xi - sh * eta, self.start[1] + sh * xi + ch * eta

    def _flat(self, t: Any, m: ModuleType) -> tuple[Any, ...]:
        om, a, v = self._om, self.amplitude, self.speed
        ch, sh = self._ch, self._sh
        ph = om * t
        s, c = m.sin(ph), m.cos(ph)
        e0 = a * s
        e1 = a * om * c
        e2 = -a * om * om * s
        e3 = -om * om * e1
        e4 = -om * om * e2
        xi = v * t
        return (
            self.start[0] + ch * xi - sh * e0,
            self.start[1] + sh * xi + ch * e0,
            ch * v - sh * e1,
            -sh * e2,
            -sh * e3,
            -sh * e4,
            sh * v + ch * e1,
            ch * e2,
            ch * e3,
            ch * e4,
            self.heading,
        )

    @classmethod
    def _random_params(cls, rng: np.random.Generator) -> dict[str, Any]:
        return {
            "amplitude": float(rng.uniform(0.2, 1.0)),
            "wavelength": float(rng.uniform(3.0, 8.0)),
            "speed": float(rng.uniform(0.2, 0.8)),
            "heading": float(rng.uniform(-math.pi, math.pi)),
        }
