"""Paths: a curve reference re-parameterised by arclength, for path following.

docs/models.md, section "References". :class:`Path` gives the geometry at arclength ``s``
(position, tangent angle, curvature ``κ(s)`` and ``dκ/ds``) and projects a point onto the
path (foot point and signed lateral distance), as the path-following controller of
LAJD (2021) needs; :func:`make_path` builds one from a reference name or object.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass
from types import ModuleType
from typing import Any

import numpy as np

from ..validation import integer, positive
from ._common import _DEFAULT_HORIZON, _set
from .base import CurveReference, Reference
from .registry import make_reference

__all__ = ["PathSample", "PathProjection", "Path", "make_path"]


@dataclass(frozen=True, slots=True, init=False)
class PathSample:
    """A path point at arclength ``s``: position, tangent angle, ``κ(s)``, ``dκ/ds``."""

    x: Any
    y: Any
    theta: Any
    kappa: Any
    dkappa_ds: Any

    def __init__(self, x: Any, y: Any, theta: Any, kappa: Any, dkappa_ds: Any) -> None:
        _set(self, "x", x)
        _set(self, "y", y)
        _set(self, "theta", theta)
        _set(self, "kappa", kappa)
        _set(self, "dkappa_ds", dkappa_ds)


@dataclass(frozen=True, slots=True)
class PathProjection:
    """Closest path point to a query point ``q``.

    ``s`` arclength of the foot point (unwrapped, continuous from the guess on a closed
    path), ``d`` the signed lateral distance (> 0 when ``q`` is to the LEFT of the path
    direction: ``d = (q − p(s)) · (−sin θ, cos θ)``), ``x, y, theta, kappa, dkappa_ds`` the
    foot point's data: the relative heading is ``α = wrap(θ_robot − theta)``.
    """

    s: Any
    d: Any
    x: Any
    y: Any
    theta: Any
    kappa: Any
    dkappa_ds: Any


class Path:
    """A curve reference re-parameterised by arclength ``s`` (for path following, LAJD (2021)).

    Built numerically: the reference is sampled on ``samples`` uniform time steps over one
    lap (closed curves, ``period`` not ``None``) or over ``[0, t_end]`` (open curves; default
    60 s); the arclength ``s(t)`` is accumulated by Simpson's rule on the analytic speed
    ``|v_r|``, and ``t(s)`` is inverted by cubic Hermite interpolation with the exact slopes
    ``dt/ds = 1/|v_r|`` (error O(h⁴)). Geometry at ``s`` comes from the analytic sample at
    ``t(s)``: tangent angle ``θ = θ_r`` (minus π for a reversing reference, so it follows the
    direction of increasing ``s``), ``κ = ω_r/|v_r|``, ``dκ/ds = (ω̇_r |v_r| − ω_r d|v_r|/dt)
    / |v_r|³``. A closed path is periodic in ``s`` with period ``length``; an open path is
    extended beyond its ends along the underlying curve (``s`` there is approximate).
    """

    __slots__ = (
        "reference",
        "closed",
        "length",
        "_t0",
        "_t1",
        "_s",
        "_t",
        "_dt",
        "_s_arr",
        "_t_arr",
        "_dt_arr",
        "_x_arr",
        "_y_arr",
        "_flip",
    )

    def __init__(
        self, reference: Reference, t_end: float | None = None, samples: int = 4000
    ) -> None:
        if not isinstance(reference, CurveReference):
            raise TypeError(f"Path needs a curve reference, got {type(reference).__name__}")
        samples = integer("Path.samples", samples, lo=16)
        self.reference = reference
        period = reference.period
        self.closed = period is not None and t_end is None
        t1 = (
            float(period)
            if period is not None and self.closed
            else positive("Path.t_end", _DEFAULT_HORIZON if t_end is None else t_end)
        )
        t = np.linspace(0.0, t1, samples + 1)
        tm = 0.5 * (t[:-1] + t[1:])
        speed = np.abs(np.asarray(reference.sample(t, np).v, dtype=float))
        speed_m = np.abs(np.asarray(reference.sample(tm, np).v, dtype=float))
        if not (np.all(speed > 0) and np.all(speed_m > 0)):
            raise ValueError(f"{reference!r}: speed vanishes, cannot parameterise by arclength")
        h = t1 / samples
        s = np.concatenate([[0.0], np.cumsum(h / 6.0 * (speed[:-1] + 4 * speed_m + speed[1:]))])
        x, y = reference.position(t, np)
        self.length = float(s[-1])
        self._t0, self._t1 = 0.0, t1
        self._s_arr, self._t_arr, self._dt_arr = s, t, 1.0 / speed
        self._x_arr, self._y_arr = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
        self._s, self._t, self._dt = list(s), list(t), list(1.0 / speed)
        self._flip = -math.pi if reference.reverse else 0.0

    @property
    def name(self) -> str:
        return self.reference.name

    def __repr__(self) -> str:
        return f"Path({self.reference!r}, length={self.length:.6g}, closed={self.closed})"

    # -- s -> t ---------------------------------------------------------------------
    def time_at(self, s: Any, m: ModuleType = math) -> Any:
        """The reference time ``t(s)`` (cubic Hermite in the arclength table)."""
        L = self.length
        if m is math:
            laps = 0.0
            if self.closed:
                laps = math.floor(s / L)
                s = s - laps * L
            elif s <= 0.0:
                return s * self._dt[0]
            elif s >= L:
                return self._t1 + (s - L) * self._dt[-1]
            i = bisect.bisect_right(self._s, s) - 1
            i = min(max(i, 0), len(self._s) - 2)
            s0, s1 = self._s[i], self._s[i + 1]
            t0, t1 = self._t[i], self._t[i + 1]
            m0, m1 = self._dt[i], self._dt[i + 1]
            tt = t0 + laps * self._t1
        else:
            s = np.asarray(s, dtype=float)
            laps = np.floor(s / L) if self.closed else np.zeros_like(s)
            s = s - laps * L
            sa = self._s_arr
            i = np.clip(np.searchsorted(sa, s, side="right") - 1, 0, len(sa) - 2)
            s0, s1 = sa[i], sa[i + 1]
            t0, t1 = self._t_arr[i], self._t_arr[i + 1]
            m0, m1 = self._dt_arr[i], self._dt_arr[i + 1]
            tt = t0 + laps * self._t1
        hs = s1 - s0
        u = (s - s0) / hs
        u2 = u * u
        u3 = u2 * u
        res = (
            tt
            + (t1 - t0) * (3.0 * u2 - 2.0 * u3)
            + hs * (m0 * (u3 - 2.0 * u2 + u) + m1 * (u3 - u2))
        )
        if m is not math and not self.closed:
            lo = s < 0.0
            hi = s > L
            res = np.where(lo, s * self._dt_arr[0], res)
            res = np.where(hi, self._t1 + (s - L) * self._dt_arr[-1], res)
        return res

    def sample_s(self, s: Any, m: ModuleType = math) -> PathSample:
        """Geometry at arclength ``s`` (float with ``math``, array with ``numpy``)."""
        r = self.reference.sample(self.time_at(s, m), m)
        sp = r.v if self._flip == 0.0 else -r.v
        dsp = r.dv if self._flip == 0.0 else -r.dv
        kappa = r.omega / sp
        dk = (r.domega * sp - r.omega * dsp) / (sp * sp * sp)
        return PathSample(r.x, r.y, r.theta + self._flip, kappa, dk)

    def position_s(self, s: Any, m: ModuleType = math) -> tuple[Any, Any]:
        return self.reference.position(self.time_at(s, m), m)

    # -- projection -----------------------------------------------------------------
    def _global_guess(self, x: Any, y: Any, m: ModuleType) -> Any:
        if m is math:
            j = int(np.argmin((self._x_arr - x) ** 2 + (self._y_arr - y) ** 2))
            return float(self._s_arr[j])
        x = np.asarray(x, dtype=float)[..., None]
        y = np.asarray(y, dtype=float)[..., None]
        j = np.argmin((self._x_arr - x) ** 2 + (self._y_arr - y) ** 2, axis=-1)
        return self._s_arr[j]

    def project(
        self, x: Any, y: Any, s_guess: Any = None, m: ModuleType = math, iters: int = 4
    ) -> PathProjection:
        """Closest point to ``(x, y)``: Newton on ``f(s) = (p(s) − q)·T(s) = 0``.

        ``f'(s) = 1 − κ d`` (``T' = κ N``), floored at 0.1 near the centre of curvature.
        ``s_guess`` (the previous ``s``) starts the iteration (fast: ``iters`` samples);
        without it a global search over the dense table (every sample point) picks the start.
        """
        s = self._global_guess(x, y, m) if s_guess is None else s_guess
        for _ in range(iters):
            p = self.sample_s(s, m)
            c, sn = m.cos(p.theta), m.sin(p.theta)
            dx, dy = x - p.x, y - p.y
            den = 1.0 - p.kappa * (dy * c - dx * sn)
            den = max(den, 0.1) if m is math else np.maximum(den, 0.1)
            s = s + (dx * c + dy * sn) / den
        p = self.sample_s(s, m)
        d = (y - p.y) * m.cos(p.theta) - (x - p.x) * m.sin(p.theta)
        return PathProjection(s, d, p.x, p.y, p.theta, p.kappa, p.dkappa_ds)


def make_path(
    name_or_obj: str | Reference | Path,
    t_end: float | None = None,
    samples: int = 4000,
    **kwargs: Any,
) -> Path:
    """A :class:`Path` from a reference name (+ its parameters), a curve reference, or a Path."""
    if isinstance(name_or_obj, Path):
        if kwargs:
            raise TypeError(f"make_path got a Path and keyword arguments {sorted(kwargs)}")
        return name_or_obj
    return Path(make_reference(name_or_obj, **kwargs), t_end=t_end, samples=samples)
