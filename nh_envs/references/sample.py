"""Reference samples and the generic flat-output map of the unicycle.

docs/models.md, section "References". A trajectory reference is a smooth flat output
``p(t) = (x_r(t), y_r(t))`` of the unicycle; :func:`flat_output_sample` turns the position's
time derivatives up to the 4th order into the reference pose, velocities and the derivatives
the controllers need (the adaptive law of Dong & Xu (2001) needs ``ω̈_r``)::

    θ_r = atan2(ẏ, ẋ)  (continuous, unwrapped)     v_r = |ṗ|  (signed for reversing)
    ω_r = (ẋ ÿ − ẏ ẍ) / v_r²                      v̇_r, ω̇_r, ω̈_r in closed form

Formulas are written on *components* (floats or ``(N,)`` arrays) with the math library
``m`` passed in (``math`` or ``numpy``), as in :mod:`nh_envs.dynamics.rigid`: the single
env samples with ``math`` on floats (a few µs per call), the vector env with ``numpy`` on
arrays, and both give the same numbers.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from types import ModuleType
from typing import Any

from ._common import _TWO_PI, _set

__all__ = ["RefSample", "flat_output_sample"]


@dataclass(frozen=True, slots=True, init=False)
class RefSample:
    """Reference pose and velocities at time ``t`` (floats, or ``(N,)`` arrays).

    ``theta`` is continuous in ``t`` (unwrapped); wrap it where an angle error is formed.
    ``v`` is signed (negative for a reversing reference); ``dv = v̇``, ``domega = ω̇``,
    ``ddomega = ω̈``.
    """

    x: Any  # [m]
    y: Any  # [m]
    theta: Any  # [rad]
    v: Any  # [m/s]
    omega: Any  # [rad/s]
    dv: Any  # [m/s²]
    domega: Any  # [rad/s²]
    ddomega: Any  # [rad/s³]

    def __init__(
        self, x: Any, y: Any, theta: Any, v: Any, omega: Any, dv: Any, domega: Any, ddomega: Any
    ) -> None:
        """One positional parameter per field (eight, as the generated ``__init__`` of the
        dataclass would take): this is the value's own constructor, not an argument list.

        Hand-written: 2x faster than the generated frozen ``__init__`` (hot path of the env).
        """
        _set(self, "x", x)
        _set(self, "y", y)
        _set(self, "theta", theta)
        _set(self, "v", v)
        _set(self, "omega", omega)
        _set(self, "dv", dv)
        _set(self, "domega", domega)
        _set(self, "ddomega", ddomega)


def flat_output_sample(
    flat: Sequence[Any], m: ModuleType = math, direction: float = 1.0
) -> RefSample:
    """The unicycle state and its derivatives from the flat output's derivatives.

    ``flat = (x, y, ẋ, ẍ, x⃛, x⁽⁴⁾, ẏ, ÿ, y⃛, y⁽⁴⁾, theta_hint)`` (what a curve's ``_flat``
    gives, :class:`~nh_envs.references.base.CurveReference`): the position, the 1st to 4th
    time derivatives ``dxk``, ``dyk`` of ``x_r(t)``, ``y_r(t)``, and a hint of the tangent
    angle (or None). Requires ``|ṗ| > 0``. ``direction = −1`` gives a reversing reference (the robot
    drives backwards along the same curve): ``v`` and ``v̇`` change sign and ``θ`` gains π;
    ``ω`` and its derivatives are unchanged. ``theta_hint`` (float or array) is any value
    within π of the continuous tangent angle ``atan2(ẏ, ẋ)``; the result is the branch of
    ``atan2`` nearest to it, ``θ = φ + 2π ⌊(hint − φ)/2π + ½⌋`` (no hint: ``θ ∈ (−π, π]``).

    Derivation (*derived*, docs/models.md "References"). With ``ṗ = (ẋ, ẏ)``, write::

        q = ẋ² + ẏ² = v²                 (speed squared)
        d = ẋ ẍ + ẏ ÿ = ½ q̇               (so q̇ = 2d)
        c = ẋ ÿ − ẏ ẍ                     (cross product, c = v² θ̇)

    and differentiate::

        ḋ = ẍ² + ÿ² + ẋ x⃛ + ẏ y⃛
        ċ = ẋ y⃛ − ẏ x⃛                     (the ẍ ÿ terms cancel)
        c̈ = ẍ y⃛ − ÿ x⃛ + ẋ y⁽⁴⁾ − ẏ x⁽⁴⁾

    Then ``v = √q``, ``v̇ = q̇/(2√q) = d/v``, and from ``ω = c/q``, i.e. ``q ω = c``:

        q̇ ω + q ω̇ = ċ             ⇒  ω̇ = (ċ − 2 d ω)/q
        q̇ ω̇ + q ω̈ = c̈ − 2 ḋ ω − 2 d ω̇   ⇒  ω̈ = (c̈ − 2 ḋ ω − 4 d ω̇)/q.
    """
    x, y, dx1, dx2, dx3, dx4, dy1, dy2, dy3, dy4, theta_hint = flat
    q = dx1 * dx1 + dy1 * dy1
    d = dx1 * dx2 + dy1 * dy2
    c = dx1 * dy2 - dy1 * dx2
    dd = dx2 * dx2 + dy2 * dy2 + dx1 * dx3 + dy1 * dy3
    dc = dx1 * dy3 - dy1 * dx3
    ddc = dx2 * dy3 - dy2 * dx3 + dx1 * dy4 - dy1 * dx4
    speed = m.sqrt(q)
    w = c / q
    dw = (dc - 2.0 * d * w) / q
    ddw = (ddc - 2.0 * dd * w - 4.0 * d * dw) / q
    phi = m.atan2(dy1, dx1)
    if theta_hint is not None:
        phi = phi + _TWO_PI * m.floor((theta_hint - phi) / _TWO_PI + 0.5)
    if direction < 0:
        return RefSample(x, y, phi + math.pi, -speed, w, -d / speed, dw, ddw)
    return RefSample(x, y, phi, speed, w, d / speed, dw, ddw)
