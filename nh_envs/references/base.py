"""The base classes :class:`Reference` and :class:`CurveReference` (flat-output curves).

docs/models.md, section "References". A :class:`Reference` samples a :class:`RefSample` at
time ``t`` (a float with ``m = math``, an array with ``m = numpy``), checks its own
feasibility on a robot (:class:`~nh_envs.references.feasibility.Feasibility`) and has a seeded
random variant; a :class:`CurveReference` only supplies the flat output's derivatives and gets
the rest from :func:`~nh_envs.references.sample.flat_output_sample`.
"""

from __future__ import annotations

import abc
import dataclasses
import math
from types import ModuleType
from typing import Any, ClassVar

import numpy as np

from ..dynamics.rigid import inverse_dynamics
from ..params import RobotParams, get_robot
from ..validation import positive
from ._common import _DEFAULT_HORIZON
from .feasibility import Feasibility
from .sample import RefSample, flat_output_sample

__all__ = ["Reference", "CurveReference"]

#: samples per chunk of the feasibility check (a few MB of temporaries)
_CHUNK = 65_536
#: the longest horizon and the most samples the feasibility check takes [s], [-]
_MAX_HORIZON = 1e6
_MAX_SAMPLES = 10**8


def _rng(seed: int | np.random.Generator | None) -> np.random.Generator:
    return seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)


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
        horizon = positive("feasibility.duration", horizon, hi=_MAX_HORIZON)
        dt = positive("feasibility.dt", dt)
        n = math.ceil((horizon + 0.5 * dt) / dt)  # the length of np.arange(0, horizon + dt/2, dt)
        if n > _MAX_SAMPLES:
            raise ValueError(
                f"feasibility samples {horizon:g} s every {dt:g} s: {n} samples, above "
                f"{_MAX_SAMPLES}; use a larger dt"
            )
        finite, vmax, wmax, tmax = True, 0.0, 0.0, 0.0
        # the grid of np.arange(0, horizon + dt/2, dt), in chunks: bounded memory at any horizon
        for start in range(0, n, _CHUNK):
            t = np.arange(start, min(start + _CHUNK, n), dtype=float) * dt
            with np.errstate(all="ignore"):
                s = self.sample(t, np)
                v = np.broadcast_to(np.asarray(s.v, dtype=float), t.shape)
                w = np.broadcast_to(np.asarray(s.omega, dtype=float), t.shape)
                vd = np.broadcast_to(np.asarray(s.dv, dtype=float), t.shape)
                wd = np.broadcast_to(np.asarray(s.domega, dtype=float), t.shape)
                tau_r, tau_l = inverse_dynamics(v, w, vd, wd, p, m=np)
                tau = np.maximum(np.abs(tau_r), np.abs(tau_l))
            if not np.all(np.isfinite(v) & np.isfinite(w) & np.isfinite(tau)):
                finite = False
                break
            vmax = max(vmax, float(np.max(np.abs(v))))
            wmax = max(wmax, float(np.max(np.abs(w))))
            tmax = max(tmax, float(np.max(tau)))
        if not finite:
            vmax = wmax = tmax = math.inf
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
        return flat_output_sample(self._flat(t, m), m, -1.0 if self.reverse else 1.0)
