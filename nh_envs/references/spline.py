"""The seeded random closed curve :class:`RandomSpline` and its uniform B-spline helpers.

docs/models.md, section "References". A periodic uniform quintic B-spline (C⁴ everywhere)
through seeded random control points, evaluated per segment in the power basis
(:func:`bspline_basis_matrix`, de Boor, *A Practical Guide to Splines*) and traversed at a
mean speed of exactly ``speed``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from fractions import Fraction
from types import ModuleType
from typing import Any, ClassVar

import numpy as np

from ..validation import boolean, integer, real
from ._common import _TWO_PI, LENGTH_RANGE, SPEED_RANGE, _set
from .base import CurveReference

__all__ = ["RandomSpline", "bspline_basis_matrix"]


def bspline_basis_matrix(degree: int = 5) -> np.ndarray:
    """Basis matrix ``M`` of the uniform B-spline: on a segment, ``p(f) = [1 f … f^d] M P``.

    ``P`` are the ``d + 1`` control points of the segment and ``f ∈ [0, 1)``. Entries from the
    cardinal B-spline ``N_d(x) = (1/d!) Σ_k (−1)^k C(d+1, k) (x − k)₊^d`` (de Boor, *A
    Practical Guide to Splines*), the weight of point ``i`` being ``N_d(f + d − i)``; computed
    exactly with fractions. Degree 5 (quintic) is C⁴ across knots.
    """
    d = degree
    mat = [[Fraction(0)] * (d + 1) for _ in range(d + 1)]
    for i in range(d + 1):
        for k in range(d - i + 1):
            coef = Fraction((-1) ** k * math.comb(d + 1, k), math.factorial(d))
            shift = d - i - k
            for j in range(d + 1):
                mat[j][i] += coef * math.comb(d, j) * Fraction(shift) ** (d - j)
    return np.array([[float(v) for v in row] for row in mat])


_M5 = bspline_basis_matrix(5)


def _spline_coeffs(ctrl: np.ndarray) -> np.ndarray:
    """Per-segment power coefficients ``(n, 6, 2)`` of the closed quintic B-spline."""
    n = ctrl.shape[0]
    idx = (np.arange(n)[:, None] + np.arange(6)[None, :]) % n
    return np.einsum("ji,kic->kjc", _M5, ctrl[idx])


def _poly_eval(coef: np.ndarray, f: np.ndarray, order: int) -> np.ndarray:
    """``order``-th derivative in ``f`` of ``Σ_j coef[..., j, :] f^j`` (numpy helper)."""
    out = np.zeros(coef.shape[:-2] + (coef.shape[-1],))
    for j in range(order, 6):
        fac = math.perm(j, order)
        out = out + fac * coef[..., j, :] * (f[..., None] ** (j - order))
    return out


@dataclass(frozen=True, slots=True)
class RandomSpline(CurveReference):
    """A seeded random closed curve: a periodic uniform quintic B-spline (C⁴ everywhere).

    Construction (deterministic given ``seed``): ``n_points`` control points at jittered
    angles around the origin (``2π(i + U(−.35, .35))/n``, random rotation and sense) and
    radii ``extent · U(0.35, 1)``. The curve ``B(u)``, ``u ∈ [0, n)``, is traversed with
    ``u = n t / T``, ``T = L / speed`` (``L`` its length), so the **mean** speed is exactly
    ``speed``. Draws whose speed varies too much along the curve
    (``min |B'| < 0.3 mean |B'|`` or ``max |B'| > 2 mean |B'|``) are rejected and redrawn
    from the same generator, so ``0.3 speed ≤ v_r ≤ 2 speed`` (> 0 everywhere). The curve is
    then scaled up, if needed, so that its curvature stays below ``max_curvature`` (checked
    on 64 points per segment with a 2 % margin); it then may extend beyond ``extent``.

    The curve is closed with lap time ``period = T`` and repeats for ``t`` outside
    ``[0, T)``; ``duration`` is the suggested horizon only. ``θ_r`` is unwrapped with a table
    of the tangent angle (64 points per segment) and the lap's winding number.
    """

    name: ClassVar[str] = "random_spline"
    seed: int = 0
    n_points: int = 8
    extent: float = 3.0  # [m], max control-point radius
    speed: float = 0.5  # [m/s], mean
    max_curvature: float = 2.0  # [1/m]
    duration: float = 40.0  # type: ignore[assignment]  # [s], suggested horizon
    reverse: bool = False
    _T: float = field(default=0.0, init=False, repr=False, compare=False)
    _rate: float = field(default=0.0, init=False, repr=False, compare=False)  # n / T
    _coef: Any = field(default=None, init=False, repr=False, compare=False)  # (n, 6, 2) in u
    _rows: Any = field(default=None, init=False, repr=False, compare=False)  # per-seg tuples
    _rows_arr: Any = field(default=None, init=False, repr=False, compare=False)
    _hint_tab: Any = field(default=None, init=False, repr=False, compare=False)
    _hint_arr: Any = field(default=None, init=False, repr=False, compare=False)
    _hint_h: float = field(default=0.0, init=False, repr=False, compare=False)
    _winding: float = field(default=0.0, init=False, repr=False, compare=False)
    _ctrl: Any = field(default=None, init=False, repr=False, compare=False)

    _PER_SEG: ClassVar[int] = 64

    def __post_init__(self) -> None:
        _set(self, "seed", integer("RandomSpline.seed", self.seed, lo=0))
        _set(self, "n_points", integer("RandomSpline.n_points", self.n_points, lo=6, hi=1000))
        _set(
            self,
            "extent",
            real("RandomSpline.extent", self.extent, lo=LENGTH_RANGE[0], hi=LENGTH_RANGE[1]),
        )
        _set(
            self,
            "speed",
            real("RandomSpline.speed", self.speed, lo=SPEED_RANGE[0], hi=SPEED_RANGE[1]),
        )
        _set(
            self,
            "max_curvature",
            real("RandomSpline.max_curvature", self.max_curvature, lo=1e-3, hi=1e3),
        )
        _set(self, "duration", real("RandomSpline.duration", self.duration, lo=1e-2, hi=1e7))
        _set(self, "reverse", boolean("RandomSpline.reverse", self.reverse))
        self._build()

    def _build(self) -> None:
        n, k = self.n_points, self._PER_SEG
        rng = np.random.default_rng(self.seed)
        f = (np.arange(k) / k)[None, :].repeat(n, 0)  # (n, k)
        for _ in range(1000):
            ang = _TWO_PI * (np.arange(n) + rng.uniform(-0.35, 0.35, n)) / n
            ang = ang + rng.uniform(0.0, _TWO_PI)
            if rng.random() < 0.5:
                ang = -ang
            rad = self.extent * rng.uniform(0.35, 1.0, n)
            ctrl = np.stack([rad * np.cos(ang), rad * np.sin(ang)], axis=1)
            coef = _spline_coeffs(ctrl)[:, None]  # (n, 1, 6, 2)
            d1 = _poly_eval(coef, f, 1)  # (n, k, 2), derivatives in u
            d2 = _poly_eval(coef, f, 2)
            sp = np.hypot(d1[..., 0], d1[..., 1])
            mean = sp.mean()
            if sp.min() < 0.3 * mean or sp.max() > 2.0 * mean:
                continue
            kap = np.abs(d1[..., 0] * d2[..., 1] - d1[..., 1] * d2[..., 0]) / sp**3
            kmax = float(kap.max())
            if kmax > self.max_curvature / 1.02:
                ctrl = ctrl * (kmax * 1.02 / self.max_curvature)
            break
        else:  # pragma: no cover - the acceptance rate is high
            raise RuntimeError(f"RandomSpline(seed={self.seed}): no acceptable draw")
        coef = _spline_coeffs(ctrl)  # (n, 6, 2), power basis in f
        # length by Simpson on the dense grid (per segment, 2k intervals)
        fs = np.linspace(0.0, 1.0, 2 * k + 1)
        d1 = _poly_eval(coef[:, None], fs[None, :].repeat(n, 0), 1)
        sp = np.hypot(d1[..., 0], d1[..., 1])
        h = 1.0 / (2 * k)
        seg_len = (
            h / 3.0 * (sp[:, 0] + sp[:, -1] + 4 * sp[:, 1:-1:2].sum(1) + 2 * sp[:, 2:-1:2].sum(1))
        )
        length = float(seg_len.sum())
        T = length / self.speed
        rate = n / T
        _set(self, "_ctrl", ctrl)
        _set(self, "_coef", coef)
        _set(self, "_T", T)
        _set(self, "_rate", rate)
        # time-derivative power coefficients per segment: x, ẋ, ẍ, x⃛, x⁽⁴⁾ then the same for y
        rows = []
        for seg in range(n):
            row: list[float] = []
            for c in (0, 1):
                a = coef[seg, :, c]
                for order in range(5):
                    scale = rate**order
                    row.extend(math.perm(j, order) * a[j] * scale for j in range(order, 6))
            rows.append(tuple(float(v) for v in row))
        _set(self, "_rows", rows)
        _set(self, "_rows_arr", np.array(rows))
        # heading-unwrap table over one lap
        m_tab = n * k
        t_tab = np.arange(m_tab + 1) * (T / m_tab)
        _, _, a1, *_, b1, _, _, _, _ = self._flat_raw(t_tab, np)
        th = np.unwrap(np.atan2(b1, a1))
        _set(self, "_hint_tab", [float(v) for v in th[:-1]])
        _set(self, "_hint_arr", th[:-1].copy())
        _set(self, "_hint_h", T / m_tab)
        _set(self, "_winding", _TWO_PI * round((th[-1] - th[0]) / _TWO_PI))

    @property
    def period(self) -> float:
        return self._T

    @property
    def control_points(self) -> np.ndarray:
        return np.array(self._ctrl)

    def _segment(self, t: Any, m: ModuleType) -> tuple[Any, Any, Any]:
        """(laps, segment index, local parameter f) for time ``t``."""
        u = t * self._rate
        n = self.n_points
        if m is math:
            laps = math.floor(u / n)
            u -= laps * n
            seg = int(u)
            if seg >= n:  # rounding at the lap boundary
                seg = n - 1
            return laps, seg, u - seg
        u = np.asarray(u, dtype=float)
        laps = np.floor(u / n)
        u = u - laps * n
        seg = np.minimum(u.astype(int), n - 1)
        return laps, seg, u - seg

    def position(self, t: Any, m: ModuleType = math) -> tuple[Any, Any]:
        _, seg, f = self._segment(t, m)
        r = self._rows[seg] if m is math else self._rows_arr[seg].T
        x = r[0] + f * (r[1] + f * (r[2] + f * (r[3] + f * (r[4] + f * r[5]))))
        y = r[20] + f * (r[21] + f * (r[22] + f * (r[23] + f * (r[24] + f * r[25]))))
        return x, y

    def _flat_raw(self, t: Any, m: ModuleType) -> tuple[Any, ...]:
        laps, seg, f = self._segment(t, m)
        r = self._rows[seg] if m is math else self._rows_arr[seg].T
        (a0, a1, a2, a3, a4, a5, b0, b1, b2, b3, b4, c0, c1, c2, c3, d0, d1, d2, e0, e1,
         p0, p1, p2, p3, p4, p5, q0, q1, q2, q3, q4, r0, r1, r2, r3, s0, s1, s2, u0, u1) = r  # fmt: skip
        return (
            a0 + f * (a1 + f * (a2 + f * (a3 + f * (a4 + f * a5)))),
            p0 + f * (p1 + f * (p2 + f * (p3 + f * (p4 + f * p5)))),
            b0 + f * (b1 + f * (b2 + f * (b3 + f * b4))),
            c0 + f * (c1 + f * (c2 + f * c3)),
            d0 + f * (d1 + f * d2),
            e0 + f * e1,
            q0 + f * (q1 + f * (q2 + f * (q3 + f * q4))),
            r0 + f * (r1 + f * (r2 + f * r3)),
            s0 + f * (s1 + f * s2),
            u0 + f * u1,
            laps,
        )

    def _flat(self, t: Any, m: ModuleType) -> tuple[Any, ...]:
        x, y, x1, x2, x3, x4, y1, y2, y3, y4, laps = self._flat_raw(t, m)
        if m is math:
            tt = t - laps * self._T
            j = int(tt / self._hint_h)
            tab = self._hint_tab
            hint = tab[min(max(j, 0), len(tab) - 1)] + laps * self._winding
        else:
            tt = np.asarray(t, dtype=float) - laps * self._T
            j = np.clip((tt / self._hint_h).astype(int), 0, len(self._hint_arr) - 1)
            hint = self._hint_arr[j] + laps * self._winding
        return x, y, x1, x2, x3, x4, y1, y2, y3, y4, hint

    @classmethod
    def _random_params(cls, rng: np.random.Generator) -> dict[str, Any]:
        return {"seed": int(rng.integers(0, 2**31 - 1))}
