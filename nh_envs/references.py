"""References: trajectories (flat outputs with analytic derivatives), paths, target poses.

``shared/spec/models.md``, section "References". A trajectory reference is a smooth flat
output ``p(t) = (x_r(t), y_r(t))`` of the unicycle. Every curve below only supplies the
position and its time derivatives up to the 4th order; the generic
:func:`flat_output_sample` turns them into the reference pose, velocities and the
derivatives the controllers need (000's adaptive law needs ``ω̈_r``)::

    θ_r = atan2(ẏ, ẋ)  (continuous, unwrapped)     v_r = |ṗ|  (signed for reversing)
    ω_r = (ẋ ÿ − ẏ ẍ) / v_r²                      v̇_r, ω̇_r, ω̈_r in closed form

Formulas are written on *components* (floats or ``(N,)`` arrays) with the math library
``m`` passed in (``math`` or ``numpy``), as in :mod:`nh_envs.dynamics.rigid`: the single
env samples with ``math`` on floats (a few µs per call), the vector env with ``numpy`` on
arrays, and both give the same numbers.

Built-ins (:data:`REFERENCES`, :func:`make_reference`): ``circle``, ``line``, ``lemniscate``
(of Gerono), ``figure_eight`` (lemniscate of Bernoulli, optionally stretched), ``sine``,
``random_spline`` (closed, seeded, periodic quintic B-spline, C⁴), ``vertical_line``
(001 §5.1). Each has validated parameters and a seeded random variant
(``Circle.random(seed)``). :class:`Path` re-parameterises any curve by arclength for path
following (curvature ``κ(s)``, projection, signed lateral distance); :class:`TargetPose` is
the constant pose of the parking task. :meth:`Reference.feasibility` checks whether the rigid
model can follow a reference exactly within the robot's torque limit (torques from
:func:`nh_envs.dynamics.rigid.inverse_dynamics`); :func:`check_feasible` warns if not.
"""

from __future__ import annotations

import abc
import bisect
import dataclasses
import math
import warnings
from dataclasses import dataclass, field
from fractions import Fraction
from types import ModuleType
from typing import Any, ClassVar

import numpy as np

from .dynamics.rigid import inverse_dynamics
from .params import RobotParams, get_robot

__all__ = [
    "RefSample",
    "flat_output_sample",
    "Feasibility",
    "Reference",
    "CurveReference",
    "Circle",
    "Line",
    "Lemniscate",
    "FigureEight",
    "Sine",
    "RandomSpline",
    "VerticalLine",
    "TargetPose",
    "REFERENCES",
    "make_reference",
    "check_feasible",
    "PathSample",
    "PathProjection",
    "Path",
    "make_path",
    "bspline_basis_matrix",
]

_TWO_PI = 2.0 * math.pi


# --------------------------------------------------------------------------------------
# samples and the generic flat-output map
# --------------------------------------------------------------------------------------
_osa = object.__setattr__


@dataclass(frozen=True, slots=True, init=False)
class RefSample:
    """Reference pose and velocities at time ``t`` (floats, or ``(N,)`` arrays).

    ``theta`` is continuous in ``t`` (unwrapped); wrap it where an angle error is formed.
    ``v`` is signed (negative for a reversing reference); ``dv = v̇``, ``domega = ω̇``,
    ``ddomega = ω̈``.
    """

    x: Any
    y: Any
    theta: Any
    v: Any
    omega: Any
    dv: Any
    domega: Any
    ddomega: Any

    def __init__(
        self, x: Any, y: Any, theta: Any, v: Any, omega: Any, dv: Any, domega: Any, ddomega: Any
    ) -> None:
        # hand-written: 2x faster than the generated frozen __init__ (hot path of the env)
        _osa(self, "x", x)
        _osa(self, "y", y)
        _osa(self, "theta", theta)
        _osa(self, "v", v)
        _osa(self, "omega", omega)
        _osa(self, "dv", dv)
        _osa(self, "domega", domega)
        _osa(self, "ddomega", ddomega)


def flat_output_sample(
    dx1: Any,
    dx2: Any,
    dx3: Any,
    dx4: Any,
    dy1: Any,
    dy2: Any,
    dy3: Any,
    dy4: Any,
    x: Any,
    y: Any,
    m: ModuleType = math,
    direction: float = 1.0,
    theta_hint: Any = None,
) -> RefSample:
    """The unicycle state and its derivatives from the flat output's derivatives.

    ``dxk``, ``dyk`` are the k-th time derivatives of ``x_r(t)``, ``y_r(t)``; ``x``, ``y`` the
    position. Requires ``|ṗ| > 0``. ``direction = −1`` gives a reversing reference (the robot
    drives backwards along the same curve): ``v`` and ``v̇`` change sign and ``θ`` gains π;
    ``ω`` and its derivatives are unchanged. ``theta_hint`` (float or array) is any value
    within π of the continuous tangent angle ``atan2(ẏ, ẋ)``; the result is the branch of
    ``atan2`` nearest to it, ``θ = φ + 2π ⌊(hint − φ)/2π + ½⌋`` (no hint: ``θ ∈ (−π, π]``).

    Derivation (*derived*, models.md "References"). With ``ṗ = (ẋ, ẏ)``, write::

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


# --------------------------------------------------------------------------------------
# validation helpers
# --------------------------------------------------------------------------------------
def _real(owner: str, name: str, value: Any, rule: str = "", ok: Any = None) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ValueError(f"{owner}.{name} must be a real number, got {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise ValueError(f"{owner}.{name} must be finite, got {value!r}")
    if ok is not None and not ok(v):
        raise ValueError(f"{owner}.{name} {rule}, got {value!r}")
    return v


def _positive(owner: str, name: str, value: Any) -> float:
    return _real(owner, name, value, "must be > 0", lambda v: v > 0)


def _pair(owner: str, name: str, value: Any) -> tuple[float, float]:
    try:
        a, b = value
    except (TypeError, ValueError):
        raise ValueError(f"{owner}.{name} must be a pair (x, y), got {value!r}") from None
    return (_real(owner, f"{name}[0]", a), _real(owner, f"{name}[1]", b))


def _bool(owner: str, name: str, value: Any) -> bool:
    if not isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{owner}.{name} must be a bool, got {value!r}")
    return bool(value)


def _set(obj: Any, name: str, value: Any) -> None:
    object.__setattr__(obj, name, value)


def _rng(seed: int | np.random.Generator | None) -> np.random.Generator:
    return seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)


# --------------------------------------------------------------------------------------
# feasibility
# --------------------------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class Feasibility:
    """Whether the rigid model can follow a reference exactly (models.md "References").

    ``max_torque`` is the largest ``|τ_i|`` that :func:`~nh_envs.dynamics.rigid.inverse_dynamics`
    needs along the reference (friction included), ``torque_limit`` the robot's.
    """

    feasible: bool
    max_speed: float  # max |v_r| [m/s]
    max_yaw_rate: float  # max |ω_r| [rad/s]
    max_torque: float  # max |τ_i| required [N m]
    torque_limit: float  # the robot's per-wheel limit [N m]
    message: str

    def __bool__(self) -> bool:
        return self.feasible


_DEFAULT_HORIZON = 60.0  # s, feasibility horizon of a reference without a duration hint


# --------------------------------------------------------------------------------------
# base classes
# --------------------------------------------------------------------------------------
class Reference(abc.ABC):
    """A reference: ``sample(t, m)`` -> :class:`RefSample`, ``position(t, m)`` -> ``(x, y)``.

    ``t`` is a float with ``m = math`` or an array with ``m = numpy``. ``period`` is the lap
    time of a closed curve (``None`` otherwise), ``duration`` the suggested horizon (the
    period by default).
    """

    __slots__ = ()
    name: ClassVar[str] = "reference"

    @abc.abstractmethod
    def sample(self, t: Any, m: ModuleType = math) -> RefSample: ...

    @abc.abstractmethod
    def position(self, t: Any, m: ModuleType = math) -> tuple[Any, Any]: ...

    @property
    def period(self) -> float | None:
        return None

    @property
    def duration(self) -> float | None:
        return self.period

    def params(self) -> dict[str, Any]:
        """The constructor keyword arguments (JSON-able), for configs and logs."""
        out: dict[str, Any] = {}
        for f in dataclasses.fields(self):  # type: ignore[arg-type]
            if f.init:
                v = getattr(self, f.name)
                out[f.name] = list(v) if isinstance(v, tuple) else v
        return out

    def feasibility(
        self,
        robot: str | RobotParams,
        duration: float | None = None,
        dt: float = 0.01,
        max_speed: float | None = None,
        max_yaw_rate: float | None = None,
    ) -> Feasibility:
        """Sample ``[0, duration]`` every ``dt`` and check the rigid model can follow exactly.

        Feasible iff ``v_r``, ``ω_r`` (and their derivatives) are finite, the torques
        ``τ = inverse_dynamics(v_r, ω_r, v̇_r, ω̇_r)`` (friction included) stay within
        ``robot.torque_limit``, and, when given, ``|v_r| ≤ max_speed``, ``|ω_r| ≤ max_yaw_rate``
        (``RobotParams`` has no speed limits). Note: a constant-speed circle on a robot with
        ``com_offset = 0`` and no friction needs no torque at all (``ν̇ = 0``, ``C(ν) = 0``),
        so only the optional speed limits can reject it. ``duration`` defaults to the
        reference's ``duration`` hint, else 60 s.
        """
        p = get_robot(robot)
        horizon = duration if duration is not None else (self.duration or _DEFAULT_HORIZON)
        horizon = _positive("feasibility", "duration", horizon)
        dt = _positive("feasibility", "dt", dt)
        t = np.arange(0.0, horizon + 0.5 * dt, dt)
        with np.errstate(all="ignore"):
            s = self.sample(t, np)
            v = np.broadcast_to(np.asarray(s.v, dtype=float), t.shape)
            w = np.broadcast_to(np.asarray(s.omega, dtype=float), t.shape)
            vd = np.broadcast_to(np.asarray(s.dv, dtype=float), t.shape)
            wd = np.broadcast_to(np.asarray(s.domega, dtype=float), t.shape)
            tau_r, tau_l = inverse_dynamics(v, w, vd, wd, p, m=np)
            tau = np.maximum(np.abs(tau_r), np.abs(tau_l))
        finite = bool(np.all(np.isfinite(v) & np.isfinite(w) & np.isfinite(tau)))
        vmax = float(np.max(np.abs(v))) if finite else math.inf
        wmax = float(np.max(np.abs(w))) if finite else math.inf
        tmax = float(np.max(tau)) if finite else math.inf
        lim = float(p.torque_limit)
        if not finite:
            ok, msg = False, "reference velocities or torques are not finite"
        elif max_speed is not None and vmax > max_speed:
            ok, msg = False, f"{self!r}: max |v_r| = {vmax:.3g} m/s above {max_speed:.3g} m/s"
        elif max_yaw_rate is not None and wmax > max_yaw_rate:
            ok = False
            msg = f"{self!r}: max |ω_r| = {wmax:.3g} rad/s above {max_yaw_rate:.3g} rad/s"
        elif tmax > lim:
            ok = False
            msg = (
                f"{self!r} needs up to {tmax:.3g} N m per wheel on robot {p.name!r}, "
                f"above its torque limit {lim:.3g} N m (max |v_r| = {vmax:.3g} m/s, "
                f"max |ω_r| = {wmax:.3g} rad/s)"
            )
        else:
            ok = True
            msg = f"feasible: max torque {tmax:.3g} of {lim:.3g} N m on {p.name!r}"
        return Feasibility(ok, vmax, wmax, tmax, lim, msg)

    # -- seeded random variant -------------------------------------------------------
    @classmethod
    def _random_params(cls, rng: np.random.Generator) -> dict[str, Any]:
        raise NotImplementedError(f"{cls.__name__} has no random variant")

    @classmethod
    def random(cls, seed: int | np.random.Generator | None = None, **overrides: Any) -> Any:
        """A seeded random instance (parameter ranges in ``_random_params``)."""
        kw = cls._random_params(_rng(seed))
        kw.update(overrides)
        return cls(**kw)


class CurveReference(Reference):
    """A flat-output curve: subclasses give ``_flat(t, m)`` =
    ``(x, y, ẋ, ẍ, x⃛, x⁽⁴⁾, ẏ, ÿ, y⃛, y⁽⁴⁾, tangent-angle hint)`` and ``position``.

    Every built-in has a ``reverse`` flag: the robot then drives the same curve backwards
    (``v_r < 0``, ``θ_r`` turned by π).
    """

    __slots__ = ()
    reverse: bool

    @abc.abstractmethod
    def _flat(self, t: Any, m: ModuleType) -> tuple[Any, ...]: ...

    def sample(self, t: Any, m: ModuleType = math) -> RefSample:
        x, y, a1, a2, a3, a4, b1, b2, b3, b4, hint = self._flat(t, m)
        return flat_output_sample(
            a1, a2, a3, a4, b1, b2, b3, b4, x, y, m, -1.0 if self.reverse else 1.0, hint
        )


# --------------------------------------------------------------------------------------
# built-in curves
# --------------------------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class Circle(CurveReference):
    """Circle of ``radius`` about ``centre`` at constant ``speed``, starting at angle ``phase``.

    ``φ(t) = phase ± (speed/radius) t`` (+ for ``ccw``), ``p = centre + radius (cos φ, sin φ)``:
    ``v_r = speed``, ``ω_r = ±speed/radius``, ``θ_r = φ ± π/2``. With ``phase = 0`` it starts
    at ``(radius, 0)`` heading π/2 (ccw). 000 §IV's case is ``Circle(radius=2, speed=2)``
    (``v_r = 2``, ``ω_r = 1``).
    """

    name: ClassVar[str] = "circle"
    radius: float = 1.0
    speed: float = 0.5
    centre: tuple[float, float] = (0.0, 0.0)
    ccw: bool = True
    phase: float = 0.0
    reverse: bool = False
    _w: float = field(default=0.0, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        o = "Circle"
        _set(self, "radius", _positive(o, "radius", self.radius))
        _set(self, "speed", _positive(o, "speed", self.speed))
        _set(self, "centre", _pair(o, "centre", self.centre))
        _set(self, "ccw", _bool(o, "ccw", self.ccw))
        _set(self, "phase", _real(o, "phase", self.phase))
        _set(self, "reverse", _bool(o, "reverse", self.reverse))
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

    ``p = start + speed t (cos h, sin h)``, ``θ_r = heading``, ``ω_r = 0``. 001 §5.3's line
    from (1, 2) with slope −26.56° is ``Line(start=(1, 2), heading=math.atan(-0.5))``.
    """

    name: ClassVar[str] = "line"
    start: tuple[float, float] = (0.0, 0.0)
    heading: float = 0.0
    speed: float = 0.5
    reverse: bool = False
    _vx: float = field(default=0.0, init=False, repr=False, compare=False)
    _vy: float = field(default=0.0, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        o = "Line"
        _set(self, "start", _pair(o, "start", self.start))
        _set(self, "heading", _real(o, "heading", self.heading))
        _set(self, "speed", _positive(o, "speed", self.speed))
        _set(self, "reverse", _bool(o, "reverse", self.reverse))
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
    """001 §5.1: ``x_r = x0``, ``y_r = speed t``, ``θ_r = 90°`` (``fierro_vertical``)."""

    name: ClassVar[str] = "vertical_line"
    x0: float = 1.0
    speed: float = 0.5
    reverse: bool = False

    def __post_init__(self) -> None:
        o = "VerticalLine"
        _set(self, "x0", _real(o, "x0", self.x0))
        _set(self, "speed", _positive(o, "speed", self.speed))
        _set(self, "reverse", _bool(o, "reverse", self.reverse))

    def position(self, t: Any, m: ModuleType = math) -> tuple[Any, Any]:
        return self.x0 + 0.0 * t, self.speed * t

    def _flat(self, t: Any, m: ModuleType) -> tuple[Any, ...]:
        z = 0.0 * t
        return (self.x0 + z, self.speed * t, z, z, z, z, self.speed + z, z, z, z, 0.5 * math.pi)

    @classmethod
    def _random_params(cls, rng: np.random.Generator) -> dict[str, Any]:
        return {"x0": float(rng.uniform(-2.0, 2.0)), "speed": float(rng.uniform(0.2, 0.8))}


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
    scale: float = 1.0
    period: float = 30.0  # type: ignore[assignment]
    centre: tuple[float, float] = (0.0, 0.0)
    reverse: bool = False
    _w: float = field(default=0.0, init=False, repr=False, compare=False)
    _hint: float = field(default=0.0, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        o = "Lemniscate"
        _set(self, "scale", _positive(o, "scale", self.scale))
        _set(self, "period", _positive(o, "period", self.period))
        _set(self, "centre", _pair(o, "centre", self.centre))
        _set(self, "reverse", _bool(o, "reverse", self.reverse))
        _set(self, "_w", _TWO_PI / self.period)
        _set(self, "_hint", _constant_hint(self, self.period))

    def position(self, t: Any, m: ModuleType = math) -> tuple[Any, Any]:
        tau = self._w * t
        s = m.sin(tau)
        return self.centre[0] + self.scale * s, self.centre[1] + self.scale * s * m.cos(tau)

    def _flat(self, t: Any, m: ModuleType) -> tuple[Any, ...]:
        w, a = self._w, self.scale
        tau = w * t
        s, c = m.sin(tau), m.cos(tau)
        s2, c2 = 2.0 * s * c, c * c - s * s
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
    scale: float = 1.5
    period: float = 30.0  # type: ignore[assignment]
    centre: tuple[float, float] = (0.0, 0.0)
    aspect: float = 1.0
    reverse: bool = False
    _w: float = field(default=0.0, init=False, repr=False, compare=False)
    _hint: float = field(default=0.0, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        o = "FigureEight"
        _set(self, "scale", _positive(o, "scale", self.scale))
        _set(self, "period", _positive(o, "period", self.period))
        _set(self, "centre", _pair(o, "centre", self.centre))
        _set(self, "aspect", _positive(o, "aspect", self.aspect))
        _set(self, "reverse", _bool(o, "reverse", self.reverse))
        _set(self, "_w", _TWO_PI / self.period)
        _set(self, "_hint", _constant_hint(self, self.period))

    def position(self, t: Any, m: ModuleType = math) -> tuple[Any, Any]:
        tau = self._w * t
        s, c = m.sin(tau), m.cos(tau)
        k = self.scale * c / (1.0 + s * s)
        return self.centre[0] + k, self.centre[1] + self.aspect * k * s

    def _flat(self, t: Any, m: ModuleType) -> tuple[Any, ...]:
        w, a = self._w, self.scale
        b = self.aspect * a
        tau = w * t
        s, c = m.sin(tau), m.cos(tau)
        s2, c2 = 2.0 * s * c, c * c - s * s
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


@dataclass(frozen=True, slots=True)
class Sine(CurveReference):
    """A sinusoid along the axis ``heading`` from ``start``, at constant axial speed::

        ξ = speed t,   η = amplitude sin(2π ξ / wavelength),   p = start + R(heading) (ξ, η)

    The forward speed along the axis is exactly ``speed``; the path speed is
    ``speed √(1 + (A k cos)²)``, ``k = 2π/wavelength``. ``θ_r`` stays within
    ``atan(A k) < π/2`` of ``heading``.
    """

    name: ClassVar[str] = "sine"
    amplitude: float = 0.5
    wavelength: float = 4.0
    speed: float = 0.5
    start: tuple[float, float] = (0.0, 0.0)
    heading: float = 0.0
    reverse: bool = False
    _om: float = field(default=0.0, init=False, repr=False, compare=False)
    _ch: float = field(default=1.0, init=False, repr=False, compare=False)
    _sh: float = field(default=0.0, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        o = "Sine"
        _set(
            self,
            "amplitude",
            _real(o, "amplitude", self.amplitude, "must be >= 0", lambda v: v >= 0),
        )
        _set(self, "wavelength", _positive(o, "wavelength", self.wavelength))
        _set(self, "speed", _positive(o, "speed", self.speed))
        _set(self, "start", _pair(o, "start", self.start))
        _set(self, "heading", _real(o, "heading", self.heading))
        _set(self, "reverse", _bool(o, "reverse", self.reverse))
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


# --------------------------------------------------------------------------------------
# random spline
# --------------------------------------------------------------------------------------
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
    extent: float = 3.0
    speed: float = 0.5
    max_curvature: float = 2.0
    duration: float = 40.0  # type: ignore[assignment]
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
        o = "RandomSpline"
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)):
            raise ValueError(f"{o}.seed must be an int, got {self.seed!r}")
        if self.seed < 0:
            raise ValueError(f"{o}.seed must be >= 0, got {self.seed!r}")
        if (
            isinstance(self.n_points, bool)
            or not isinstance(self.n_points, (int, np.integer))
            or self.n_points < 6
        ):
            raise ValueError(f"{o}.n_points must be an int >= 6, got {self.n_points!r}")
        _set(self, "seed", int(self.seed))
        _set(self, "n_points", int(self.n_points))
        _set(self, "extent", _positive(o, "extent", self.extent))
        _set(self, "speed", _positive(o, "speed", self.speed))
        _set(self, "max_curvature", _positive(o, "max_curvature", self.max_curvature))
        _set(self, "duration", _positive(o, "duration", self.duration))
        _set(self, "reverse", _bool(o, "reverse", self.reverse))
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


# --------------------------------------------------------------------------------------
# target pose (parking)
# --------------------------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class TargetPose(Reference):
    """A constant target pose for parking (001 §4.2/§5.2: the origin); all rates are zero."""

    name: ClassVar[str] = "target_pose"
    x: float = 0.0
    y: float = 0.0
    theta: float = 0.0

    def __post_init__(self) -> None:
        for k in ("x", "y", "theta"):
            _set(self, k, _real("TargetPose", k, getattr(self, k)))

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


# --------------------------------------------------------------------------------------
# registry
# --------------------------------------------------------------------------------------
REFERENCES: dict[str, type[Reference]] = {
    "circle": Circle,
    "line": Line,
    "lemniscate": Lemniscate,
    "figure_eight": FigureEight,
    "sine": Sine,
    "random_spline": RandomSpline,
    "vertical_line": VerticalLine,
}


def _init_kwargs(cls: type) -> list[str]:
    """The constructor keywords of a built-in (its ``init`` dataclass fields)."""
    return [f.name for f in dataclasses.fields(cls) if f.init]


def _json_to_py(value: Any) -> Any:
    return tuple(value) if isinstance(value, list) else value


def make_reference(name_or_obj: str | Reference, **kwargs: Any) -> Reference:
    """A built-in reference by name with keyword parameters, or a :class:`Reference` as is.

    Unknown name -> ``ValueError`` listing the names; unknown keyword -> ``TypeError``
    naming it with the valid ones; invalid value -> ``ValueError`` naming the field. Lists
    are accepted where pairs are expected (JSON configs).
    """
    if isinstance(name_or_obj, Reference):
        if kwargs:
            raise TypeError(
                f"make_reference got a {type(name_or_obj).__name__} instance and keyword "
                f"arguments {sorted(kwargs)}; pass one or the other"
            )
        return name_or_obj
    if not isinstance(name_or_obj, str):
        raise TypeError(
            f"reference must be a name or a Reference, got {type(name_or_obj).__name__}"
        )
    try:
        cls = REFERENCES[name_or_obj]
    except KeyError:
        raise ValueError(
            f"unknown reference {name_or_obj!r}; choose one of {sorted(REFERENCES)} "
            "or pass a Reference"
        ) from None
    valid = _init_kwargs(cls)
    unknown = sorted(set(kwargs) - set(valid))
    if unknown:
        raise TypeError(
            f"reference {name_or_obj!r} has no parameter(s) {unknown}; valid: {sorted(valid)}"
        )
    return cls(**{k: _json_to_py(v) for k, v in kwargs.items()})


def check_feasible(
    reference: Reference,
    robot: str | RobotParams,
    duration: float | None = None,
    dt: float = 0.01,
    max_speed: float | None = None,
    max_yaw_rate: float | None = None,
) -> Feasibility:
    """:meth:`Reference.feasibility`, warning (``UserWarning``) when infeasible."""
    res = reference.feasibility(robot, duration, dt, max_speed, max_yaw_rate)
    if not res.feasible:
        warnings.warn(f"infeasible reference: {res.message}", UserWarning, stacklevel=2)
    return res


# --------------------------------------------------------------------------------------
# paths (arclength parameterisation)
# --------------------------------------------------------------------------------------
@dataclass(frozen=True, slots=True, init=False)
class PathSample:
    """A path point at arclength ``s``: position, tangent angle, ``κ(s)``, ``dκ/ds``."""

    x: Any
    y: Any
    theta: Any
    kappa: Any
    dkappa_ds: Any

    def __init__(self, x: Any, y: Any, theta: Any, kappa: Any, dkappa_ds: Any) -> None:
        _osa(self, "x", x)
        _osa(self, "y", y)
        _osa(self, "theta", theta)
        _osa(self, "kappa", kappa)
        _osa(self, "dkappa_ds", dkappa_ds)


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
    """A curve reference re-parameterised by arclength ``s`` (for path following, 003).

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
        if isinstance(samples, bool) or not isinstance(samples, int) or samples < 16:
            raise ValueError(f"Path.samples must be an int >= 16, got {samples!r}")
        self.reference = reference
        period = reference.period
        self.closed = period is not None and t_end is None
        t1 = (
            float(period)
            if period is not None and self.closed
            else _positive("Path", "t_end", _DEFAULT_HORIZON if t_end is None else t_end)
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
