"""The plant contract and the registry of plants by name (``plant="rigid"`` ...).

A plant is a state layout and a pure step: the new state is a function of
``(state, torque, disturbance, robot, dt)`` alone (and of the plant's options). A plant may
keep *caches* (the pymunk plant keeps one engine world per row), but nothing a step reads from
them may change its numbers: there is no hidden dynamic state, so a state array can be copied,
stepped twice or pickled freely.

State
    Batched arrays of shape ``(N, state_dim)``. Every plant shares the layout of the first five
    components, ``(x, y, θ, φR, φL)``: pose of the axle midpoint P0 [m, m, rad] and wheel
    angles [rad]. The velocity part is the plant's own (rigid: ``(v, ω)``; flexible:
    ``(u, w, ω, ΩR, ΩL)``; pymunk: ``(u, w, ω)``), read through :meth:`Plant.observe`.
Input
    ``torque (N, 2)`` = (τR, τL) [N m], saturated at ``±torque_limit`` by :meth:`Plant.step`
    (once, for every plant); ``disturbance (N, 2)`` = (d_v, d_ω) [N, N m]; both held over the
    control period ``dt`` [s] (zero-order hold).
Parameters
    ``robot``: a :class:`~nh_envs.params.RobotParams` (the same robot on every row) or a
    :class:`~nh_envs.params.BatchedRobotParams` (one robot per row), the plant's *true* robot;
    the plant's own options (``n_substeps`` and :attr:`Plant.options`).

The contract
    * ``initial_state(pose (N, 3), velocity (N, 2), robot) -> (state, events)``
    * ``step(state, torque, disturbance, robot, dt) -> (state, events)``: saturates the
      torques with :func:`rigid.saturate`, then calls the plant's :meth:`Plant._advance` with
      ``n_sub = n_substeps(robot)``.
    * ``step_scalar(s, torque, disturbance, robot, dt) -> (s, events)``: the same on one
      tuple of floats (the single env's fast path): :func:`rigid.saturate_scalar`, then
      :meth:`Plant._advance_scalar` (by default :meth:`Plant._advance` with N = 1).
    * ``named(components)``: the state by name, the plant's :attr:`Plant.State` (a NamedTuple
      class: ``RigidState(x, y, theta, phi_r, phi_l, v, omega)`` ...); the scalar path's
      states are such values.
    * ``n_substeps(robot) -> int``: the substep policy, ``fixed_substeps`` when the user set
      ``n_substeps=``.
    * ``observe`` / ``observe_scalar``: the measured quantities.
    * ``is_valid(state, robot)`` / ``is_valid_scalar(s, robot, bounds)``: whether a state is
      finite and within the physical bounds of :mod:`nh_envs.dynamics.bounds` (the envs end
      the episode with ``numerical_failure`` on the first invalid state). The defaults read
      :meth:`Plant.observe`; the rigid and the flexible plant check their components directly
      (a few float comparisons on the single env's fast path).

    *Events* are discrete outcomes of a step, a mapping from the names in
    :attr:`Plant.event_names` to ``(N,)`` bool arrays (batched) or bools (scalar). A plant
    without events (rigid, flexible) returns the shared, read-only :data:`NO_EVENTS`, so the
    fast path allocates nothing; the pymunk plant returns ``{"collision": ...}`` (the chassis
    touched a wall or an obstacle during the step; after ``initial_state``, the start pose
    overlaps one).
"""

from __future__ import annotations

import importlib
import math
from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping
from types import MappingProxyType
from typing import Any, ClassVar

import numpy as np

from ..errors import unexpected_kwargs
from ..params import Robot
from ..validation import integer
from . import rigid
from .bounds import StateBounds, limit_row, state_bounds
from .inputs import Inputs

__all__ = [
    "NO_EVENTS",
    "MAX_SUBSTEPS",
    "Events",
    "ScalarEvents",
    "ScalarState",
    "ScalarStep",
    "Pair",
    "Rows",
    "BatchStep",
    "Plant",
    "measured",
    "RigidPlant",
    "PLANTS",
    "make_plant",
    "register_plant",
]

#: a batched step's events: name -> ``(N,)`` bool array
Events = Mapping[str, np.ndarray]
#: a scalar step's events: name -> bool
ScalarEvents = Mapping[str, bool]
ScalarState = tuple[float, ...]  # one env's plant state, as floats
Pair = tuple[float, float]  # a wheel pair (τR, τL) [N m] or a body pair (d_v [N], d_ω [N m])
ScalarStep = tuple[ScalarState, ScalarEvents]  # the new state and the step's events
Rows = np.ndarray  # (N, ...) rows of a batch: states (N, state_dim), torques (N, 2) ...
BatchStep = tuple[np.ndarray, Events]  # the new (N, state_dim) states and the step's events
#: the events of a plant that has none: one shared, read-only empty mapping
NO_EVENTS: Mapping[str, Any] = MappingProxyType({})
#: the most substeps per control period ``n_substeps=`` accepts (a step's cost is linear in it)
MAX_SUBSTEPS = 10_000


def measured(v: Any, om: Any, om_r: Any, om_l: Any, slip: Any) -> dict[str, np.ndarray]:
    """:meth:`Plant.observe`'s dict from ``(N,)`` columns: the velocity ``(v, ω)`` of P0, the
    wheel speeds and the ``(N, 3)`` slip velocities ``(w, s_R, s_L)``."""
    return {
        "velocity": np.stack([v, om], axis=-1),
        "wheel_speeds": np.stack([om_r, om_l], axis=-1),
        "slip": slip,
    }


class Plant(ABC):
    """Base class of the plants: the contract of the module docstring.

    Subclasses define :attr:`name`, :attr:`state_dim`, :attr:`options` (and
    :attr:`event_names` if they report events) and implement :meth:`n_substeps`,
    :meth:`initial_state`, :meth:`_advance` and :meth:`observe`; :meth:`_advance_scalar` and
    :meth:`observe_scalar` may be overridden for speed. Apart from their options (and caches)
    plants are stateless.
    """

    name: ClassVar[str]
    state_dim: ClassVar[int]
    #: keyword options the plant accepts (beyond ``n_substeps``), with their defaults
    options: ClassVar[dict[str, Any]] = {}
    #: the keys of the events :meth:`step` and :meth:`initial_state` return
    event_names: ClassVar[tuple[str, ...]] = ()
    #: the kind of each state component (:data:`~nh_envs.dynamics.bounds.STATE_KINDS`), for
    #: :meth:`is_valid`; empty: :meth:`is_valid` reads :meth:`observe` instead
    state_kinds: ClassVar[tuple[str, ...]] = ()
    #: the state by name: a NamedTuple class whose fields are the layout (``RigidState`` ...);
    #: None (a plug-in plant that has none): plain tuples
    State: ClassVar[Any] = None

    def named(self, components: Any) -> tuple[Any, ...]:
        """The state's components (floats, or the ``(N,)`` columns ``rows.T`` of a batch) by
        name: a :attr:`State`, or a plain tuple for a plant without one."""
        return tuple(components) if self.State is None else self.State._make(components)

    def __init__(self, n_substeps: int | None = None, **options: Any) -> None:
        unknown = [k for k in options if k not in self.options]
        if unknown:
            raise unexpected_kwargs(
                f"plant {self.name!r}",
                unknown,
                f"it accepts {sorted(self.options) + ['n_substeps']}",
                what="option",
            )
        #: substeps per control period set by the user; None lets :meth:`n_substeps` choose
        self.fixed_substeps: int | None = (
            None if n_substeps is None else integer("n_substeps", n_substeps, lo=1, hi=MAX_SUBSTEPS)
        )
        self.config = {**self.options, **options}

    @abstractmethod
    def n_substeps(self, robot: Robot) -> int:
        """Substeps per control period: :attr:`fixed_substeps` if set, else the plant's policy."""

    # -- batched API --------------------------------------------------------------
    @abstractmethod
    def initial_state(
        self, pose: np.ndarray, velocity: np.ndarray, robot: Robot
    ) -> tuple[np.ndarray, Events]:
        """State rows from poses ``(N, 3)`` and body velocities ``(N, 2)`` = (v, ω), and the
        events of the start (each row on its own: no dependence on a bigger batch)."""

    def step(
        self,
        state: np.ndarray,
        torque: np.ndarray,
        disturbance: np.ndarray,
        robot: Robot,
        dt: float,
    ) -> tuple[np.ndarray, Events]:
        """Advance ``(N, state_dim)`` by ``dt`` with torques ``(N, 2)`` (saturated here) and
        disturbances ``(N, 2)`` held; returns the new state and the step's events."""
        tau = rigid.saturate(np.asarray(torque, dtype=float), robot)
        return self.advance(state, tau, disturbance, robot, dt)

    def advance(
        self, state: np.ndarray, tau: np.ndarray, disturbance: np.ndarray, robot: Robot, dt: float
    ) -> tuple[np.ndarray, Events]:
        """:meth:`step` with the torques ``tau`` already saturated (the envs' step core
        saturates them once, :func:`nh_envs.sim.step.actuate`)."""
        state = np.asarray(state, dtype=float)
        d = np.zeros_like(tau) if disturbance is None else np.asarray(disturbance, dtype=float)
        return self._advance(state, tau, d, robot, dt, self.n_substeps(robot))

    @abstractmethod
    def _advance(
        self, state: Rows, tau: Rows, disturbance: Rows, robot: Robot, dt: float, n_sub: int
    ) -> BatchStep:
        """:meth:`step` with the torques already saturated, in ``n_sub`` substeps."""

    @abstractmethod
    def observe(self, state: np.ndarray, robot: Robot) -> dict[str, np.ndarray]:
        """Measured quantities: ``velocity (N,2)`` = (v, ω) of P0, ``wheel_speeds (N,2)``,
        ``slip (N,3)`` = (w, sR, sL) slip velocities [m/s] (zero on the rigid plant)."""

    def is_finite(self, state: np.ndarray) -> np.ndarray:
        """Rows whose state is finite (see :meth:`is_valid`, which also bounds it)."""
        return np.all(np.isfinite(state), axis=-1)

    def is_valid(
        self, state: np.ndarray, robot: Robot, bounds: StateBounds | None = None
    ) -> np.ndarray:
        """Rows of ``(N, state_dim)`` that are finite and within ``bounds`` (by default
        :func:`~nh_envs.dynamics.bounds.state_bounds` of ``robot``): a numerical failure ends
        the episode at the first invalid row. With :attr:`state_kinds`, every component
        within the bound of its kind; else the position and :meth:`observe`'s velocity, wheel
        speeds and lateral slip (and every component finite)."""
        b = state_bounds(robot) if bounds is None else bounds
        state = np.asarray(state, dtype=float)
        if self.state_kinds:  # one comparison per component (NaN fails it)
            with np.errstate(invalid="ignore"):
                return np.all(np.abs(state) <= limit_row(b, self.state_kinds), axis=-1)
        with np.errstate(all="ignore"):
            obs = self.observe(state, robot)
            vel, wheels, slip = obs["velocity"], obs["wheel_speeds"], obs["slip"]
            ok = np.all(np.isfinite(state), axis=-1)
            ok &= (np.abs(state[:, 0]) <= b.position) & (np.abs(state[:, 1]) <= b.position)
            ok &= (np.abs(vel[:, 0]) <= b.speed) & (np.abs(vel[:, 1]) <= b.yaw_rate)
            ok &= np.all(np.abs(wheels) <= np.asarray(b.wheel_speed)[..., None], axis=-1)
            ok &= np.abs(slip[:, 0]) <= b.speed
        return ok

    # -- scalar fast path (single env) --------------------------------------------
    def step_scalar(
        self,
        s: tuple[float, ...],
        torque: tuple[float, float],
        disturbance: tuple[float, float],
        robot: Robot,
        dt: float,
    ) -> tuple[tuple[float, ...], ScalarEvents]:
        """One env's :meth:`step` on a tuple of floats (``robot`` a ``RobotParams``)."""
        return self.advance_scalar(s, rigid.saturate_scalar(torque, robot), disturbance, robot, dt)

    def advance_scalar(
        self,
        s: tuple[float, ...],
        tau: tuple[float, float],
        disturbance: tuple[float, float],
        robot: Robot,
        dt: float,
    ) -> tuple[tuple[float, ...], ScalarEvents]:
        """:meth:`step_scalar` with the torques ``tau`` already saturated (the single env's
        step core saturates them once, :func:`nh_envs.sim.step.actuate`)."""
        return self._advance_scalar(s, tau, disturbance, robot, dt, self.n_substeps(robot))

    def _advance_scalar(
        self, s: ScalarState, tau: Pair, disturbance: Pair, robot: Robot, dt: float, n_sub: int
    ) -> ScalarStep:
        """:meth:`step_scalar` with the torques saturated. Default: :meth:`_advance`, N = 1."""
        out, events = self._advance(
            np.array([s], dtype=float),
            np.array([tau], dtype=float),
            np.array([disturbance], dtype=float),
            robot,
            dt,
            n_sub,
        )
        flags = {k: bool(v[0]) for k, v in events.items()} if events else NO_EVENTS
        return self.named(float(c) for c in out[0]), flags

    def observe_scalar(self, s: tuple[float, ...], robot: Robot) -> tuple[float, ...]:
        """``(v, ω, ΩR, ΩL, slip_w, slip_R, slip_L)`` for one state tuple."""
        obs = self.observe(np.array([s]), robot)
        return (*obs["velocity"][0], *obs["wheel_speeds"][0], *obs["slip"][0])

    def is_valid_scalar(self, s: tuple[float, ...], robot: Robot, bounds: StateBounds) -> bool:
        """:meth:`is_valid` for one state tuple (``bounds``: the robot's, computed once per
        episode). Default: the same rule on :meth:`observe_scalar`."""
        if not all(map(math.isfinite, s)):
            return False
        v, w, om_r, om_l, slip_w = self.observe_scalar(s, robot)[:5]
        b = bounds
        return bool(
            abs(s[0]) <= b.position
            and abs(s[1]) <= b.position
            and abs(v) <= b.speed
            and abs(w) <= b.yaw_rate
            and abs(om_r) <= b.wheel_speed
            and abs(om_l) <= b.wheel_speed
            and abs(slip_w) <= b.speed
        )


class RigidPlant(Plant):
    """The rigid (ε = 0, no-slip) plant of :mod:`nh_envs.dynamics.rigid`, RK4 with substeps.

    Substeps (``n_substeps=None``): one RK4 step per control period when the shaft friction
    is smooth (viscous only: 4e-7 m against Radau over 10 s at dt = 0.02), and 8 when a
    Coulomb term is present, whose ``tanh(Ω/Ω_s)`` bends sharply at each wheel reversal
    (8 substeps: ≤ 3e-7 m; 2 substeps: 1e-4 m). ``tests/test_rigid.py`` measures both.
    """

    name = "rigid"
    state_dim = rigid.STATE_DIM
    State = rigid.RigidState
    options: ClassVar[dict[str, Any]] = {}
    # (x, y, θ, φR, φL, v, ω): the wheel speeds follow from v, ω and are bounded with them
    state_kinds = ("position", "position", "angle", "angle", "angle", "speed", "yaw_rate")

    def n_substeps(self, robot: Robot) -> int:
        if self.fixed_substeps is not None:
            return self.fixed_substeps
        cc = robot.coulomb_friction
        coulomb = bool(np.any(cc > 0)) if isinstance(cc, np.ndarray) else cc > 0
        return 8 if coulomb else 1

    def initial_state(
        self, pose: np.ndarray, velocity: np.ndarray, robot: Robot
    ) -> tuple[np.ndarray, Events]:
        return rigid.initial_state(pose, velocity), NO_EVENTS

    def _advance(
        self, state: Rows, tau: Rows, disturbance: Rows, robot: Robot, dt: float, n_sub: int
    ) -> BatchStep:
        return rigid.advance(state, tau, robot, dt, n_sub, disturbance), NO_EVENTS

    def observe(self, state: np.ndarray, robot: Robot) -> dict[str, np.ndarray]:
        v, w = state[:, rigid.V], state[:, rigid.W]
        om_r, om_l = rigid.wheel_speeds(v, w, robot)
        return measured(v, w, om_r, om_l, np.zeros((state.shape[0], 3)))

    def _advance_scalar(
        self, s: ScalarState, tau: Pair, disturbance: Pair, robot: Robot, dt: float, n_sub: int
    ) -> ScalarStep:
        u = Inputs(tau[0], tau[1], disturbance[0], disturbance[1])
        return rigid.step_components(s, u, robot, dt, n_sub, math), NO_EVENTS

    def observe_scalar(self, s: tuple[float, ...], robot: Robot) -> tuple[float, ...]:
        v, w = s[rigid.V], s[rigid.W]
        om_r, om_l = rigid.wheel_speeds(v, w, robot)
        return (v, w, om_r, om_l, 0.0, 0.0, 0.0)

    def is_valid_scalar(self, s: tuple[float, ...], robot: Robot, bounds: StateBounds) -> bool:
        # abs(nan) <= bound is False: the comparisons also reject NaN and inf
        x, y, th, phr, phl, v, w = s
        pos = bounds.position
        return (
            abs(x) <= pos
            and abs(y) <= pos
            and abs(v) <= bounds.speed
            and abs(w) <= bounds.yaw_rate
            and math.isfinite(th)
            and math.isfinite(phr)
            and math.isfinite(phl)
        )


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
