"""The plant protocol and the registry of plants by name (``plant="rigid"`` ...).

A plant is a state layout plus ``step(state, torque, disturbance, robot, dt)`` on batched
arrays of shape ``(N, state_dim)``. Every plant shares the layout of the first five
components, ``(x, y, θ, φR, φL)``: pose of the axle midpoint and wheel angles. The
velocity part is the plant's own (rigid: ``(v, ω)``; flexible: ``(u, w, ω, ΩR, ΩL)``), read
through :meth:`Plant.observe`.

``robot`` is a :class:`~nh_envs.params.RobotParams` (the same robot on every row) or a
:class:`~nh_envs.params.BatchedRobotParams` (one robot per row); it is the plant's *true*
robot. Torques are saturated inside ``step``.
"""

from __future__ import annotations

import importlib
import math
from abc import ABC, abstractmethod
from collections.abc import Callable
from typing import Any, ClassVar

import numpy as np

from . import rigid

__all__ = ["Plant", "RigidPlant", "PLANTS", "make_plant", "register_plant"]


class Plant(ABC):
    """Base class of the plants. Subclasses are stateless apart from their options."""

    name: ClassVar[str]
    state_dim: ClassVar[int]
    #: keyword options the plant accepts (beyond ``n_substeps``), with their defaults
    options: ClassVar[dict[str, Any]] = {}

    def __init__(self, n_substeps: int | None = None, **options: Any) -> None:
        unknown = sorted(set(options) - set(self.options))
        if unknown:
            raise TypeError(
                f"plant {self.name!r} got unknown option(s) {unknown}; "
                f"it accepts {sorted(self.options) + ['n_substeps']}"
            )
        if n_substeps is not None and (
            not isinstance(n_substeps, (int, np.integer)) or n_substeps < 1
        ):
            raise ValueError(f"n_substeps must be an integer >= 1 or None, got {n_substeps!r}")
        #: substeps per control period; None lets the plant choose (:meth:`substeps`)
        self.n_substeps: int | None = None if n_substeps is None else int(n_substeps)
        self.config = {**self.options, **options}

    # -- batched API --------------------------------------------------------------
    @abstractmethod
    def initial_state(self, pose: np.ndarray, velocity: np.ndarray, robot: Any) -> np.ndarray:
        """State rows from poses ``(N, 3)`` and body velocities ``(N, 2)`` = (v, ω)."""

    @abstractmethod
    def step(
        self, state: np.ndarray, torque: np.ndarray, disturbance: np.ndarray, robot: Any, dt: float
    ) -> np.ndarray:
        """Advance ``(N, state_dim)`` by ``dt`` with torques ``(N, 2)`` held (saturated here)."""

    @abstractmethod
    def observe(self, state: np.ndarray, robot: Any) -> dict[str, np.ndarray]:
        """Measured quantities: ``velocity (N,2)`` = (v, ω) of P0, ``wheel_speeds (N,2)``,
        ``slip (N,3)`` = (w, sR, sL) slip velocities [m/s] (zero on the rigid plant)."""

    # -- scalar fast path (single env) --------------------------------------------
    def step_scalar(
        self,
        s: tuple[float, ...],
        torque: tuple[float, float],
        disturbance: tuple[float, float],
        robot: Any,
        dt: float,
    ) -> tuple[float, ...]:
        """One env's step on a tuple of floats. Default: the batched step with N = 1."""
        out = self.step(np.array([s]), np.array([torque]), np.array([disturbance]), robot, dt)
        return tuple(float(c) for c in out[0])

    def observe_scalar(self, s: tuple[float, ...], robot: Any) -> tuple[float, ...]:
        """``(v, ω, ΩR, ΩL, slip_w, slip_R, slip_L)`` for one state tuple."""
        obs = self.observe(np.array([s]), robot)
        return (*obs["velocity"][0], *obs["wheel_speeds"][0], *obs["slip"][0])

    def is_finite(self, state: np.ndarray) -> np.ndarray:
        """Rows whose state is finite (a numerical failure ends the episode)."""
        return np.all(np.isfinite(state), axis=-1)


class RigidPlant(Plant):
    """The rigid (ε = 0, no-slip) plant of :mod:`nh_envs.dynamics.rigid`, RK4 with substeps.

    Substeps (``n_substeps=None``): one RK4 step per control period when the shaft friction
    is smooth (viscous only: 4e-7 m against Radau over 10 s at dt = 0.02), and 8 when a
    Coulomb term is present, whose ``tanh(Ω/Ω_s)`` bends sharply at each wheel reversal
    (8 substeps: ≤ 3e-7 m; 2 substeps: 1e-4 m). ``tests/test_rigid.py`` measures both.
    """

    name = "rigid"
    state_dim = rigid.STATE_DIM
    options: ClassVar[dict[str, Any]] = {}

    def substeps(self, robot: Any) -> int:
        if self.n_substeps is not None:
            return self.n_substeps
        return 8 if np.any(np.asarray(robot.coulomb_friction) > 0) else 1

    def initial_state(self, pose: np.ndarray, velocity: np.ndarray, robot: Any) -> np.ndarray:
        return rigid.initial_state(pose, velocity)

    def step(
        self, state: np.ndarray, torque: np.ndarray, disturbance: np.ndarray, robot: Any, dt: float
    ) -> np.ndarray:
        return rigid.step(state, torque, robot, dt, self.substeps(robot), disturbance)

    def observe(self, state: np.ndarray, robot: Any) -> dict[str, np.ndarray]:
        v, w = state[:, rigid.V], state[:, rigid.W]
        om_r, om_l = rigid.wheel_speeds(v, w, robot)
        return {
            "velocity": np.stack([v, w], axis=-1),
            "wheel_speeds": np.stack([om_r, om_l], axis=-1),
            "slip": np.zeros((state.shape[0], 3)),
        }

    def step_scalar(
        self,
        s: tuple[float, ...],
        torque: tuple[float, float],
        disturbance: tuple[float, float],
        robot: Any,
        dt: float,
    ) -> tuple[float, ...]:
        tr, tl = rigid.saturate_scalar(torque, robot)
        n_sub = self.n_substeps or (8 if robot.coulomb_friction > 0 else 1)
        return rigid.step_components(
            s, tr, tl, disturbance[0], disturbance[1], robot, dt, n_sub, math
        )

    def observe_scalar(self, s: tuple[float, ...], robot: Any) -> tuple[float, ...]:
        v, w = s[rigid.V], s[rigid.W]
        om_r, om_l = rigid.wheel_speeds(v, w, robot)
        return (v, w, om_r, om_l, 0.0, 0.0, 0.0)


def _lazy(module: str, cls: str) -> Callable[..., Plant]:
    """A factory that imports ``nh_envs.dynamics.<module>`` only when the plant is built."""

    def factory(**options: Any) -> Plant:
        try:
            mod = importlib.import_module(f"nh_envs.dynamics.{module}")
        except ImportError as exc:  # an optional extra is missing
            raise ImportError(
                f"the {module!r} plant needs an optional dependency ({exc.name}); "
                f"install it with: pip install 'nh-envs[{module.split('_')[0]}]'"
            ) from exc
        return getattr(mod, cls)(**options)

    factory.__name__ = f"{cls}_factory"
    return factory


#: name -> factory; options are the plant's keyword options.
PLANTS: dict[str, Callable[..., Plant]] = {
    "rigid": RigidPlant,
    "pymunk": _lazy("pymunk_plant", "PymunkPlant"),
    "flexible": _lazy("flexible", "FlexiblePlant"),
}


def register_plant(name: str, factory: Callable[..., Plant]) -> None:
    """Add a plant to :data:`PLANTS`; a duplicate name raises ``ValueError``."""
    if name in PLANTS:
        raise ValueError(f"plant {name!r} is already registered")
    PLANTS[name] = factory


def make_plant(name: str, **options: Any) -> Plant:
    """Build a plant by name; unknown names raise ``ValueError`` listing the choices."""
    try:
        factory = PLANTS[name]
    except KeyError:
        raise ValueError(f"unknown plant {name!r}; choose one of {sorted(PLANTS)}") from None
    return factory(**options)
