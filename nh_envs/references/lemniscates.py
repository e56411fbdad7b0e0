"""The figure-eight curves: lemniscates of Gerono and of Bernoulli.

docs/models.md, section "References". Both are closed curves of winding number 0, so one
constant ``theta_hint`` (:func:`_constant_hint`, the middle of the tangent angle's range over
a lap) selects the continuous branch of ``θ_r`` for :func:`flat_output_sample
<nh_envs.references.sample.flat_output_sample>`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from types import ModuleType
from typing import Any, ClassVar

import numpy as np

from ..validation import boolean, pair, real
from ._common import _TWO_PI, COORD_BOUND, LENGTH_RANGE, PERIOD_RANGE, _set
from .base import CurveReference

__all__ = ["Lemniscate", "FigureEight"]


def _constant_hint(ref: CurveReference, period: float, n: int = 4096) -> float:
    """Mid-range of the continuous tangent angle over one lap of a zero-winding curve.

    Starting from the ``atan2`` branch at ``t = 0``, the unwrapped tangent angle of a
    figure-eight stays in a range narrower than 2π (its winding number is 0), so the middle
    of that range is a valid constant ``theta_hint`` for :func:`flat_output_sample`.
    """
    t = np.linspace(0.0, period, n + 1)
    _, _, a1, *_, b1, _, _, _, _ = ref._flat(t, np)
    th = np.unwrap(np.atan2(b1, a1))
    lo, hi = float(th.min()), float(th.max())
    if hi - lo > _TWO_PI - 0.5 or abs(th[-1] - th[0]) > 1e-6:
        raise AssertionError(f"{type(ref).__name__}: tangent angle is not zero-winding")
    return 0.5 * (lo + hi)


def _lap_trig(w: float, t: Any, m: ModuleType) -> tuple[Any, Any, Any, Any]:
    """``(sin τ, cos τ, sin 2τ, cos 2τ)`` at the lap angle ``τ = w t``."""
    tau = w * t
    s, c = m.sin(tau), m.cos(tau)
    return s, c, 2.0 * s * c, c * c - s * s


def _check_lap(ref: Lemniscate | FigureEight) -> None:
    """Validate (and normalise) the ``scale``, ``period`` and ``centre`` of a figure-eight."""
    cls = type(ref).__name__
    _set(ref, "scale", real(f"{cls}.scale", ref.scale, lo=LENGTH_RANGE[0], hi=LENGTH_RANGE[1]))
    _set(ref, "period", real(f"{cls}.period", ref.period, lo=PERIOD_RANGE[0], hi=PERIOD_RANGE[1]))
    _set(ref, "centre", pair(f"{cls}.centre", ref.centre, lo=-COORD_BOUND, hi=COORD_BOUND))


def _finish_lap(ref: Lemniscate | FigureEight) -> None:
    """Validate ``reverse``, then set the lap rate ``_w = 2π/period`` and the constant
    ``_hint`` (the curve's other fields validated first: the hint samples the curve)."""
    _set(ref, "reverse", boolean(f"{type(ref).__name__}.reverse", ref.reverse))
    _set(ref, "_w", _TWO_PI / ref.period)
    _set(ref, "_hint", _constant_hint(ref, ref.period))


@dataclass(frozen=True, slots=True)
class Lemniscate(CurveReference):
    """Lemniscate of Gerono, one lap per ``period``::

        τ = 2π t / period,   x = cx + scale sin τ,   y = cy + scale sin τ cos τ

    It starts at the centre heading π/4, runs the right lobe clockwise and the left lobe
    counter-clockwise; width 2·scale, height scale. Regular everywhere:
    ``|ṗ| = scale (2π/period) √(cos²τ + cos²2τ) ≥ (√7/4) scale 2π/period > 0``.
    Peak speed ``√2 scale 2π/period`` (≈ 0.30 m/s with the defaults).
    """

    name: ClassVar[str] = "lemniscate"
    scale: float = 1.0  # [m]
    period: float = 30.0  # type: ignore[assignment]  # [s], lap time
    centre: tuple[float, float] = (0.0, 0.0)  # [m]
    reverse: bool = False
    _w: float = field(default=0.0, init=False, repr=False, compare=False)
    _hint: float = field(default=0.0, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        _check_lap(self)
        _finish_lap(self)

    def position(self, t: Any, m: ModuleType = math) -> tuple[Any, Any]:
        tau = self._w * t
        s = m.sin(tau)
        return self.centre[0] + self.scale * s, self.centre[1] + self.scale * s * m.cos(tau)

    def _flat(self, t: Any, m: ModuleType) -> tuple[Any, ...]:
        w, a = self._w, self.scale
        s, c, s2, c2 = _lap_trig(w, t, m)
        aw = a * w
        aw2 = aw * w
        aw3 = aw2 * w
        aw4 = aw3 * w
        return (
            self.centre[0] + a * s,
            self.centre[1] + 0.5 * a * s2,
            aw * c,
            -aw2 * s,
            -aw3 * c,
            aw4 * s,
            aw * c2,
            -2.0 * aw2 * s2,
            -4.0 * aw3 * c2,
            8.0 * aw4 * s2,
            self._hint,
        )

    @classmethod
    def _random_params(cls, rng: np.random.Generator) -> dict[str, Any]:
        scale = float(rng.uniform(1.0, 3.0))
        peak = float(rng.uniform(0.2, 0.8))  # peak speed [m/s]
        return {"scale": scale, "period": math.sqrt(2.0) * scale * _TWO_PI / peak}


@dataclass(frozen=True, slots=True)
class FigureEight(CurveReference):
    """Lemniscate of Bernoulli (stretched by ``aspect`` in y), one lap per ``period``::

        τ = 2π t / period,  D = 1 + sin²τ,
        x = cx + scale cos τ / D,   y = cy + aspect · scale sin τ cos τ / D

    Distinct from :class:`Lemniscate` (Gerono): a rational curve with rounder, flatter lobes
    (height ≈ 0.71·scale·aspect for a width of 2·scale) that starts at the right tip
    ``(cx + scale, cy)`` heading π/2 and runs the right lobe counter-clockwise. Derivatives of
    ``N/D`` by the Leibniz recursion ``f⁽ᵏ⁾ = (N⁽ᵏ⁾ − Σⱼ C(k,j) D⁽ʲ⁾ f⁽ᵏ⁻ʲ⁾)/D``. Regular
    (``|ṗ| > 0``) for every ``aspect > 0``.
    """

    name: ClassVar[str] = "figure_eight"
    scale: float = 1.5  # [m], half width
    period: float = 30.0  # type: ignore[assignment]  # [s], lap time
    centre: tuple[float, float] = (0.0, 0.0)  # [m]
    aspect: float = 1.0  # [-], y stretch
    reverse: bool = False
    _w: float = field(default=0.0, init=False, repr=False, compare=False)
    _hint: float = field(default=0.0, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        _check_lap(self)
        _set(self, "aspect", real("FigureEight.aspect", self.aspect, lo=1e-3, hi=1e3))
        _finish_lap(self)

    def position(self, t: Any, m: ModuleType = math) -> tuple[Any, Any]:
        tau = self._w * t
        s, c = m.sin(tau), m.cos(tau)
        k = self.scale * c / (1.0 + s * s)
        return self.centre[0] + k, self.centre[1] + self.aspect * k * s

    def _flat(self, t: Any, m: ModuleType) -> tuple[Any, ...]:
        w, a = self._w, self.scale
        b = self.aspect * a
        s, c, s2, c2 = _lap_trig(w, t, m)
        w2 = w * w
        w3 = w2 * w
        w4 = w3 * w
        d0 = 1.0 + s * s
        d1, d2, d3, d4 = w * s2, 2.0 * w2 * c2, -4.0 * w3 * s2, -8.0 * w4 * c2
        inv = 1.0 / d0
        # x = N/D with N = a cos τ
        x0 = a * c * inv
        x1 = (-a * w * s - d1 * x0) * inv
        x2 = (-a * w2 * c - 2.0 * d1 * x1 - d2 * x0) * inv
        x3 = (a * w3 * s - 3.0 * d1 * x2 - 3.0 * d2 * x1 - d3 * x0) * inv
        x4 = (a * w4 * c - 4.0 * d1 * x3 - 6.0 * d2 * x2 - 4.0 * d3 * x1 - d4 * x0) * inv
        # y = N/D with N = (b/2) sin 2τ
        y0 = 0.5 * b * s2 * inv
        y1 = (b * w * c2 - d1 * y0) * inv
        y2 = (-2.0 * b * w2 * s2 - 2.0 * d1 * y1 - d2 * y0) * inv
        y3 = (-4.0 * b * w3 * c2 - 3.0 * d1 * y2 - 3.0 * d2 * y1 - d3 * y0) * inv
        y4 = (8.0 * b * w4 * s2 - 4.0 * d1 * y3 - 6.0 * d2 * y2 - 4.0 * d3 * y1 - d4 * y0) * inv
        return (
            self.centre[0] + x0,
            self.centre[1] + y0,
            x1,
            x2,
            x3,
            x4,
            y1,
            y2,
            y3,
            y4,
            self._hint,
        )

    @classmethod
    def _random_params(cls, rng: np.random.Generator) -> dict[str, Any]:
        return {
            "scale": float(rng.uniform(1.0, 3.0)),
            "period": float(rng.uniform(25.0, 60.0)),
            "aspect": float(rng.uniform(0.6, 1.4)),
        }
