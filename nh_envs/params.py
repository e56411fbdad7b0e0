"""Robot parameters (``RobotParams``) and the paper presets.

Units are SI. Conventions (docs/models.md, "Conventions"): the pose ``(x, y, θ)`` is the axle
midpoint P0, the right wheel sits at body ``(0, −b)``, the left at ``(0, +b)``, and the centre
of mass is ``a`` ahead of P0.

Sources of the presets
----------------------
* ``fierro_lewis``: R. Fierro and F. L. Lewis, "Control of a nonholonomic mobile robot:
  backstepping kinematics into dynamics", J. Robotic Systems 14(3), 1997, §5.1:
  m = 10 kg, I = 5 kg m² about P0, r = 0.05 m, R = b = 0.5 m.
* ``dong_xu``: W. Dong and W. L. Xu, "Adaptive tracking control of uncertain nonholonomic
  dynamic system", IEEE TAC 46(3), 2001, §IV: m = 1, I = 1, R = 0.25, L = 0.5.
* ``pioneer_p3dx``: LAJD (2021), "Trajectory tracking control of wheeled autonomous
  vehicles with slipping", Latin American Journal of Development 3(6), §4.1: m = 17 kg,
  I_c = 0.537 kg m², I_w = 0.0023 kg m², l = 0.2 m, b = 0.24 m, r = 0.095 m.
* ``pioneer_p3at``: X. Lang, "A trajectory tracking controller design for a nonholonomic
  mobile robot", ECE517 course report, 2013 (EKF calibration of a Pioneer 3-AT; the report does
  not list the robot's numbers). Mass, wheel and track from the maker's published
  P3-AT figures (Adept MobileRobots P3-AT data sheet: 12 kg, 21.5 cm wheels, ≈ 40 cm track);
  the inertias are *chosen* (see the preset).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from .validation import real, real_fields

__all__ = [
    "Robot",
    "ShaftFrictionParams",
    "RobotParams",
    "ROBOT_RANGES",
    "PRESETS",
    "get_robot",
    "stack_params",
    "BatchedRobotParams",
]


def _mass_eff(p: Any) -> Any:
    """M̄₁₁ = m + 2 I_w / r² [kg]."""
    return p.mass + 2.0 * p.wheel_inertia / p.wheel_radius**2


def _inertia_eff(p: Any) -> Any:
    """M̄₂₂ = I_G + m a² + 2 b² I_w / r² [kg m²]."""
    return (
        p.inertia
        + p.mass * p.com_offset**2
        + 2.0 * p.half_track**2 * p.wheel_inertia / p.wheel_radius**2
    )


#: the range of every numeric field of :class:`RobotParams` (closed intervals, SI units as in
#: the field comments): physical enough for any wheeled robot, and narrow enough that no
#: division or product of the dynamics overflows or divides by zero
ROBOT_RANGES: dict[str, tuple[float, float]] = {
    "mass": (1e-3, 1e6),
    "inertia": (1e-6, 1e6),
    "wheel_radius": (1e-3, 10.0),
    "half_track": (1e-3, 100.0),
    "torque_limit": (1e-6, 1e6),
    "wheel_inertia": (0.0, 1e3),
    "com_offset": (-10.0, 10.0),
    "viscous_friction": (0.0, 1e6),
    "coulomb_friction": (0.0, 1e6),
    "coulomb_speed": (1e-6, 1e6),
    "lookahead": (0.0, 100.0),
}


@dataclass(frozen=True, slots=True)
class RobotParams:
    """Physical parameters of a differential-drive robot driven by wheel torques.

    Variants are built with ``dataclasses.replace`` (or :meth:`replace`), which re-validates.
    """

    # every field is a finite real within the range stated after it (checked at construction,
    # the error names the field): a robot out of these ranges is refused
    mass: float  # m, total mass, chassis + wheels, in [1e-3, 1e6] [kg]
    inertia: float  # I_G, yaw inertia about the centre of mass, in [1e-6, 1e6] [kg m^2]
    wheel_radius: float  # r, in [1e-3, 10] [m]
    half_track: float  # b, wheel to the axis of symmetry, in [1e-3, 100] [m]
    torque_limit: float  # per-wheel saturation |tau_i| <= torque_limit, in [1e-6, 1e6] [N m]
    wheel_inertia: float = 0.0  # I_w, spin inertia of one wheel (0 allowed), in [0, 1e3] [kg m^2]
    com_offset: float = 0.0  # a, centre of mass ahead of P0 (Fierro & Lewis's d), in [-10, 10] [m]
    viscous_friction: float = 0.0  # c_v, per-wheel viscous shaft friction, in [0, 1e6] [N m s]
    coulomb_friction: float = 0.0  # c_c, per-wheel Coulomb shaft friction, in [0, 1e6] [N m]
    coulomb_speed: float = (
        0.1  # Omega_s, tanh smoothing speed of the Coulomb term, in [1e-6, 1e6] [rad/s]
    )
    lookahead: float = (
        0.0  # l, output point ahead of P0 used by LAJD (2021)'s controller, in [0, 100] [m]
    )
    name: str = field(default="custom", compare=False)  # preset name, for display only
    # derived, computed once in __post_init__ (read by the hot scalar path)
    mass_eff: float = field(init=False, repr=False, compare=False)  # M̄₁₁ [kg]
    inertia_eff: float = field(init=False, repr=False, compare=False)  # M̄₂₂ [kg m^2]

    def __post_init__(self) -> None:
        real_fields(self, skip=("name", "mass_eff", "inertia_eff"), optional=False)
        for name, (lo, hi) in ROBOT_RANGES.items():
            real(f"RobotParams.{name}", getattr(self, name), lo=lo, hi=hi)
        # derived quantities (docs/models.md, "Rigid model"; Fierro & Lewis (1997), eq. (11) at P0 with wheel inertia):
        # M̄ = diag(m + 2 I_w / r², I_G + m a² + 2 b² I_w / r²)
        object.__setattr__(self, "mass_eff", _mass_eff(self))
        object.__setattr__(self, "inertia_eff", _inertia_eff(self))

    def replace(self, **changes: Any) -> RobotParams:
        """``dataclasses.replace`` with validation; unknown fields raise ``TypeError``."""
        names = {f.name for f in dataclasses.fields(self)}
        unknown = sorted(set(changes) - names)
        if unknown:
            raise TypeError(f"RobotParams has no field(s) {unknown}; valid fields: {sorted(names)}")
        return dataclasses.replace(self, **changes)

    def scaled(self, **factors: float) -> RobotParams:
        """A copy with fields multiplied by factors, e.g. ``scaled(mass=1.5, inertia=1.5)``."""
        for k, v in factors.items():
            real(f"factor {k}", v)
        return self.replace(**{k: getattr(self, k) * float(v) for k, v in factors.items()})


# Paper presets. Torque limits of the paper robots are *chosen*: the papers do not saturate,
# and reference runs of their experiments peaked at ~92 N m (Fierro-Lewis gains from a 2 m
# initial error) and 22-80 N m (Dong-Xu); 150 N m leaves a margin above both.
PRESETS: dict[str, RobotParams] = {
    "fierro_lewis": RobotParams(
        name="fierro_lewis",
        mass=10.0,
        # Fierro & Lewis (1997) §5.1 gives I = 5 kg m^2 about P0; I_G = 5 - m a^2 with the chosen a below.
        inertia=5.0 - 10.0 * 0.1**2,
        wheel_radius=0.05,
        half_track=0.5,
        wheel_inertia=0.0,
        # chosen: Fierro & Lewis (1997) have a centre-of-mass offset d but gives no value; 0.1 m exercises the
        # gyroscopic terms C(nu) without dominating them.
        com_offset=0.1,
        torque_limit=150.0,  # chosen, see above
    ),
    "dong_xu": RobotParams(
        name="dong_xu",
        mass=1.0,
        inertia=1.0,
        wheel_radius=0.25,
        half_track=0.5,
        wheel_inertia=0.0,
        com_offset=0.0,
        torque_limit=150.0,  # chosen, see above
    ),
    "pioneer_p3dx": RobotParams(
        name="pioneer_p3dx",
        mass=17.0,
        inertia=0.537,
        wheel_radius=0.095,
        half_track=0.24,
        wheel_inertia=0.0023,
        com_offset=0.0,
        lookahead=0.2,
        # chosen: a realistic wheel torque for the P3-DX's 12 V gearmotors (38.3:1 gearhead),
        # of the order of a few N m at the wheel; LAJD (2021) does not give one.
        torque_limit=3.0,
    ),
    "pioneer_p3at": RobotParams(
        name="pioneer_p3at",
        mass=12.0,
        # chosen: uniform box of the P3-AT's 0.51 m x 0.50 m footprint, m (L^2 + W^2) / 12.
        inertia=12.0 * (0.508**2 + 0.497**2) / 12.0,
        wheel_radius=0.11,
        half_track=0.2,
        # chosen: two 0.4 kg solid discs per side lumped into one wheel, 2 * 0.5 * 0.4 * r^2.
        wheel_inertia=0.4 * 0.11**2,
        com_offset=0.0,
        # chosen: the P3-AT's geared (49.8:1) motors give a few N m at each wheel.
        torque_limit=5.0,
    ),
}


def get_robot(robot: str | RobotParams) -> RobotParams:
    """A preset by name, or the ``RobotParams`` itself."""
    if isinstance(robot, RobotParams):
        return robot
    if isinstance(robot, str):
        try:
            return PRESETS[robot]
        except KeyError:
            raise ValueError(
                f"unknown robot preset {robot!r}; choose one of {sorted(PRESETS)} "
                "or pass a RobotParams"
            ) from None
    raise TypeError(f"robot must be a preset name or a RobotParams, got {type(robot).__name__}")


class ShaftFrictionParams(Protocol):
    """What the shaft friction reads of a robot (``τ_f = c_v Ω + c_c tanh(Ω/Ω_s)``)."""

    @property
    def viscous_friction(self) -> Any: ...  # c_v [N m s]
    @property
    def coulomb_friction(self) -> Any: ...  # c_c [N m]
    @property
    def coulomb_speed(self) -> Any: ...  # Ω_s [rad/s]


class Robot(ShaftFrictionParams, Protocol):
    """What the dynamics read of a robot: a :class:`RobotParams` (floats) or a
    :class:`BatchedRobotParams` (``(N,)`` arrays, one robot per row). Units as in
    :class:`RobotParams`."""

    @property
    def mass(self) -> Any: ...  # m [kg]
    @property
    def inertia(self) -> Any: ...  # I_G [kg m^2]
    @property
    def wheel_radius(self) -> Any: ...  # r [m]
    @property
    def half_track(self) -> Any: ...  # b [m]
    @property
    def torque_limit(self) -> Any: ...  # τ_max [N m]
    @property
    def wheel_inertia(self) -> Any: ...  # I_w [kg m^2]
    @property
    def com_offset(self) -> Any: ...  # a [m]
    @property
    def mass_eff(self) -> Any: ...  # M̄₁₁ [kg]
    @property
    def inertia_eff(self) -> Any: ...  # M̄₂₂ [kg m^2]


@dataclass(frozen=True, slots=True)
class BatchedRobotParams:
    """``RobotParams`` with each numeric field an ``(N,)`` array (one robot per row).

    Every dynamics function reads fields by attribute, so it accepts either class.
    """

    mass: np.ndarray
    inertia: np.ndarray
    wheel_radius: np.ndarray
    half_track: np.ndarray
    torque_limit: np.ndarray
    wheel_inertia: np.ndarray
    com_offset: np.ndarray
    viscous_friction: np.ndarray
    coulomb_friction: np.ndarray
    coulomb_speed: np.ndarray
    lookahead: np.ndarray

    @property
    def mass_eff(self) -> np.ndarray:
        return _mass_eff(self)

    @property
    def inertia_eff(self) -> np.ndarray:
        return _inertia_eff(self)


_NUMERIC = [f.name for f in dataclasses.fields(RobotParams) if f.init and f.name != "name"]


def stack_params(robots: list[RobotParams]) -> BatchedRobotParams:
    """Stack N validated ``RobotParams`` into one ``BatchedRobotParams``."""
    return BatchedRobotParams(
        **{k: np.array([getattr(r, k) for r in robots], dtype=float) for k in _NUMERIC}
    )
