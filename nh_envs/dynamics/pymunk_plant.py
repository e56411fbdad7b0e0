"""Pymunk plant: the robot in an independent 2-D physics engine, with Coulomb tyres and walls.

pymunk is imported by this module only, and this module only when ``plant="pymunk"`` is built
(``PLANTS["pymunk"]`` is a lazy factory): ``pip install 'nh-envs[pymunk]'``.

State
    ``s = (x, y, θ, φR, φL, u, w, ω)`` (:data:`STATE_DIM` = 8): pose of the axle midpoint P0
    [m, m, rad] and wheel angles [rad] (the five components shared with every plant), then the
    body velocities of P0: forward ``u`` and lateral ``w`` [m/s] and the yaw rate ``ω``
    [rad/s]. The wheels roll without longitudinal slip, so their spin rates are not states:
    ``Ω_i = (u ± bω)/r`` (:func:`nh_envs.dynamics.rigid.wheel_speeds`) holds at every stored
    state, and ``w`` is the lateral slip (zero while the tyres grip).
Input
    ``τ = (τR, τL)`` wheel torques [N m], saturated at ``±torque_limit``; ``τ_d = (d_v, d_ω)``
    the generalised disturbance of the rigid plant (a force along the heading at P0 [N] and a
    yaw moment [N m]); both held over the control period.
Parameters
    The robot (:class:`~nh_envs.params.RobotParams` or ``BatchedRobotParams``: m, I_G, a, r,
    b, I_w and the shaft friction) and the plant's options: ``grip`` µ_f (default 1.0, dry
    floor), ``obstacles`` (a JSON-able list of circles and boxes, :func:`parse_obstacles`),
    ``arena`` (half-extent of the walled rectangle centred on the origin [m]: one number or
    ``[half_width, half_height]``; default 100 m, which no tracking reference of the suite
    reaches; ``math.inf`` for no walls), ``footprint`` (``[length, width]`` of the collision
    box centred on P0 [m]; default ``[2b, 2.2b]``: the track plus 10 % for the tyres) and
    ``n_substeps`` (default :data:`DEFAULT_SUBSTEPS`).

Model (docs/models.md, "Pymunk plant": the standard top-down tyre technique)
-------------------------------------------------------------------------------------
The chassis is one pymunk body of mass ``m`` and yaw inertia ``I_G`` about its centre of mass,
which sits ``a`` ahead of P0 (the body's ``center_of_gravity``); its collision shape is the
footprint box. Pymunk integrates the chassis (semi-implicit Euler: positions first, then the
contact solver) and resolves contacts with the walls and obstacles (static shapes, inelastic,
Coulomb friction 0.5 chassis-on-wall, *chosen*). The wheels live outside the engine. After
each pymunk substep of length ``h`` the wheel-ground contact acts on the chassis velocities
``ν = (u, w, ω)`` (body frame at P0) as impulses:

* at wheel ``i`` (body ``(0, ∓b)``), the drive ``(τ_i − τ_f,i)/r`` along the heading, with the
  rigid plant's shaft friction ``τ_f,i(Ω_i)`` (:func:`~nh_envs.dynamics.rigid.shaft_friction`),
  and the rolling constraint ``r Ω_i⁺ = u⁺ ± b ω⁺`` against the wheel spin inertia ``I_w``
  (``I_w Ω̇_i = τ_i − τ_f,i − r F^x_i``, docs/models.md "Flexible model"): the wheel inertia
  enters as on the rigid plant, ``M̄₁₁ = m + 2I_w/r²``, ``M̄₂₂ = I_G + m a² + 2b²I_w/r²``;
* at the axle (both wheels see the same lateral velocity ``w``), the lateral impulse ``J``
  that cancels ``w``, clipped to the Coulomb limit ``|J| ≤ µ_f (N_R + N_L) h``, with
  ``N_i = m g / 2`` the static load of one drive wheel (the flexible plant's choice: castor
  and centre-of-mass offset ignored). It acts along the axle *at mid-substep*: the chassis
  turns by ``Δθ`` during the pymunk substep, so seen from the end pose it acts along
  ``e_J = (sin δ, cos δ, 0)``, ``δ = Δθ/2``.

In generalised coordinates ``ν`` at P0, with ``e_R = (1, 0, b)``, ``e_L = (1, 0, −b)`` and
``M₀ = [[m, 0, 0], [0, m, m a], [0, m a, I_G + m a²]]`` (the chassis mass matrix about P0), one
impulse step solves the linear system (*derived*)::

    A ν⁺ = M₀ ν' + Σ_i e_i [h (τ_i − τ_f,i(Ω_i)) + (I_w + h k_i) Ω_i] / r + h (d_v, 0, d_ω) + e_J J
    A = M₀ + Σ_i (I_w + h k_i) / r² e_i e_iᵀ,        k_i = ∂τ_f,i/∂Ω (≥ 0)

where ``ν'`` is the chassis velocity after the pymunk substep (in the end pose, changed by
contacts) and ``Ω_i`` the wheel spin before it. The shaft friction is linearly implicit
(``τ_f(Ω⁺) ≈ τ_f(Ω) + k (Ω⁺ − Ω)`` with the slope ``k`` of
:func:`~nh_envs.dynamics.rigid.shaft_friction_slope`), so a stiff Coulomb ``tanh`` never
destabilises the step.
``J`` is first chosen so that ``w⁺ = 0`` and then clipped to the Coulomb limit: while it is
within the limit the tyres grip and the stored state satisfies the rigid plant's constraint
exactly; beyond it the robot skids and ``w`` (the reported lateral slip) grows. ``A`` is
symmetric positive definite and solved in closed form (cofactors).

Why mid-substep (*derived*): pymunk keeps the chassis velocity fixed in the world while the
body turns, so at the end pose a forward speed ``u`` shows a lateral velocity ``−u sin Δθ``.
Cancelling it along the end-pose axle (a projection on the constraint) also shortens the
velocity to ``u cos Δθ``: a drag ``m u ω² h / 2`` on the forward motion, O(h) but growing
with ``u ω²`` (on the full-torque spin of ``fierro_lewis`` it stalled the robot at
``u = 2a/h``, where it cancels the gyroscopic push ``m a ω²``: 97 % of the torque work lost).
Along the mid-substep axle the impulse turns the velocity with the body instead (``|V|`` kept
exactly when ``a = 0``) and the constraint does no work to O(h³) per substep. In a skid the
Coulomb impulse opposes the slip and is tilted by ``f δ``, ``f = |J| / |J_grip|`` < 1 the
share of the turning it supplies: continuous at the grip limit, untilted in a deep skid,
where the body may turn by radians per substep (``δ`` means nothing then) and the friction
dissipates ``µ_f m g |w|``.

With grip this is the rigid plant discretised at first order: the trajectory agrees with the
rigid plant to O(h) (``tests/test_pymunk.py`` measures the tolerances and the first-order
convergence, also far outside the linear range) and the kinetic energy gains the work of the
torques to O(h²). The O(h) part is the pose: pymunk moves the body with the velocity of the
start of the substep, so e.g. the heading lags by ``h (ω(t) − ω(0)) / 2``. The tyres grip as
long as the rigid motion's lateral acceleration of the centre of mass, ``v ω + a ω̇``, stays
below ``µ_f g``.

Determinism and pickling
------------------------
Each env row has its own pymunk space, a *cache* (robots never see one another; one space per
row keeps a sub-env's numbers identical to a single env's). The space is built lazily and the
body is overwritten from the state array at every step, so the plant is a function of the
state: the only hidden engine state, the contact cache (warm starting), is dropped after any
step that touched something. Pickling drops the spaces; they are rebuilt on the next step.

Collisions are the plant's one event (:attr:`PymunkPlant.event_names`): ``step`` returns
``{"collision": (N,) bool}``, True for the rows whose chassis touched a wall or an obstacle
during the step, and ``initial_state`` the rows whose start pose overlaps one (tested in a
scratch space, so a row's flag never depends on its index in the batch); ``step_scalar``
returns ``{"collision": bool}``. Wheel inertia does not enter the engine's contact solver
(which sees the chassis alone); the next impulse step passes the wheels' momentum on.
"""

from __future__ import annotations

import math
from typing import Any, ClassVar

import numpy as np
import pymunk

try:  # the C functions pymunk wraps: 3x faster per substep than its attribute properties
    from pymunk._chipmunk_cffi import lib as _lib
except ImportError:  # pragma: no cover - a pymunk without the private module: public API
    _lib = None

from ..params import Robot
from ..validation import positive
from . import rigid
from .flexible import FlexibleParams
from .inputs import Inputs, state_tuple
from .obstacles import DEFAULT_ARENA, Obstacle, footprint_size, parse_arena, parse_obstacles
from .plant import BatchStep, Events, Pair, Plant, Rows, ScalarState, ScalarStep, measured
from .tyre import Row, contact_impulse, row_params

__all__ = [
    "STATE_DIM",
    "PymunkState",
    "DEFAULT_SUBSTEPS",
    "DEFAULT_ARENA",
    "Obstacle",
    "parse_obstacles",
    "parse_arena",
    "footprint_size",
    "initial_state",
    "PymunkPlant",
]

STATE_DIM = 8
X, Y, TH, PHR, PHL, U, WLAT, OM = range(8)


#: the state by name: ``PymunkState(x, y, theta, phi_r, phi_l, u, w, omega)``
PymunkState = state_tuple(
    "PymunkState",
    ("u", "w", "omega"),
    __name__,
    "The pymunk plant's state by name: the shared pose and wheel angles, the forward and "
    "lateral velocity ``u, w`` of P0 [m/s] and the yaw rate ``omega`` [rad/s] (module "
    "docstring).",
)


#: substeps per control period (h = 2 ms at dt = 0.02 s): the first-order engine needs them
#: (tests/test_pymunk.py: rigid-plant agreement and its O(h) convergence)
DEFAULT_SUBSTEPS = 10
_G = FlexibleParams().g  # [m/s²], the normal loads of the flexible plant's grip
_WALL_FRICTION = 0.5  # chassis-on-wall Coulomb coefficient (chosen: painted wood/metal)
_WALL_THICKNESS = 1.0  # [m] walls are thick boxes outside the arena (no tunnelling)
_ROBOT_TYPE = 1  # pymunk collision type of the chassis
_SLOP = 1e-4  # [m] allowed overlap of contacts (pymunk's default, 0.1, assumes pixels)
_ITERATIONS = 20  # contact-solver iterations per substep (pymunk's default is 10)


def initial_state(pose: np.ndarray, velocity: np.ndarray) -> np.ndarray:
    """State rows ``(x, y, θ, 0, 0, v, 0, ω)`` from poses ``(N, 3)`` and ``(v, ω)`` ``(N, 2)``."""
    pose = np.atleast_2d(np.asarray(pose, dtype=float))
    vel = np.atleast_2d(np.asarray(velocity, dtype=float))
    n = pose.shape[0]
    z = np.zeros((n, 1))
    return np.concatenate([pose, z, z, vel[:, :1], z, vel[:, 1:2]], axis=1)


# -- the engine --------------------------------------------------------------------------------
class _World:
    """One row's pymunk space: static walls and obstacles, and the chassis body."""

    def __init__(self, arena: tuple[float, float], obstacles: tuple[Obstacle, ...]) -> None:
        space = pymunk.Space()
        space.gravity = (0.0, 0.0)
        space.collision_slop = _SLOP
        space.iterations = _ITERATIONS
        static = space.static_body
        shapes: list[pymunk.Shape] = []
        ax, ay = arena
        t = _WALL_THICKNESS
        if math.isfinite(ax) and math.isfinite(ay):
            for cx, cy, w, h in (
                (ax + t / 2, 0.0, t, 2 * ay + 2 * t),
                (-ax - t / 2, 0.0, t, 2 * ay + 2 * t),
                (0.0, ay + t / 2, 2 * ax + 2 * t, t),
                (0.0, -ay - t / 2, 2 * ax + 2 * t, t),
            ):
                shapes.append(_box(static, (cx, cy), (w, h), 0.0))
        for ob in obstacles:
            if ob.kind == "circle":
                shapes.append(pymunk.Circle(static, ob.radius, ob.center))
            else:
                shapes.append(_box(static, ob.center, ob.size, ob.angle))
        for s in shapes:
            s.friction = _WALL_FRICTION
            s.elasticity = 0.0
        space.add(*shapes)
        self.touched = False

        def on_touch(arbiter: Any, space: Any, data: Any) -> Any:
            self.touched = True
            return True  # pymunk 6 wants a bool from pre_solve; pymunk 7 ignores it

        if hasattr(space, "on_collision"):  # pymunk >= 7
            space.on_collision(_ROBOT_TYPE, None, pre_solve=on_touch)
        else:  # pragma: no cover - pymunk 6
            handler = space.add_wildcard_collision_handler(_ROBOT_TYPE)  # type: ignore[attr-defined]
            handler.pre_solve = on_touch
        self.space = space
        self.body: pymunk.Body | None = None
        self.shape: pymunk.Shape | None = None
        self.key: tuple[float, ...] = ()

    def set_robot(self, p: Row, size: tuple[float, float]) -> None:
        """(Re)build the chassis if the robot changed (or after :meth:`forget_contacts`)."""
        key = (p.mass, p.inertia, p.com_offset, *size)
        if key == self.key:
            return
        if self.body is not None and self.shape is not None:
            self.space.remove(self.body, self.shape)
        body = pymunk.Body(p.mass, p.inertia)
        shape = pymunk.Poly.create_box(body, size)
        shape.friction = 1.0
        shape.elasticity = 0.0
        shape.collision_type = _ROBOT_TYPE
        self.space.add(body, shape)
        body.center_of_gravity = (p.com_offset, 0.0)
        self.space.step(0.0)  # a no-op step: pymunk's wrapper checks the new body's mass once
        self.body, self.shape, self.key = body, shape, key

    def forget_contacts(self) -> None:
        """Drop the engine's memory of a contact, so that the next step depends on the state
        only: the contact cache (warm starting) and the body's position-correction velocity
        (the solver's bias, which pymunk carries into the next substep). A new chassis is built
        at the next :meth:`set_robot`."""
        self.key = ()

    def overlaps(self) -> bool:
        """Whether the chassis, where it stands now, overlaps a wall or an obstacle."""
        assert self.shape is not None
        return any(q.shape is not None for q in self.space.shape_query(self.shape))


def _box(body: Any, center: tuple[float, float], size: tuple[float, float], angle: float) -> Any:
    c, s = math.cos(angle), math.sin(angle)
    hw, hh = 0.5 * size[0], 0.5 * size[1]
    verts = [
        (center[0] + c * px - s * py, center[1] + s * px + c * py)
        for px, py in ((-hw, -hh), (hw, -hh), (hw, hh), (-hw, hh))
    ]
    return pymunk.Poly(body, verts)


class PymunkPlant(Plant):
    """The robot in pymunk with Coulomb tyres, walls and obstacles (module docstring).

    Options: ``grip`` (µ_f > 0, default 1.0), ``obstacles`` (list of dicts,
    :func:`parse_obstacles`), ``arena`` (half-extent(s) [m], default 100), ``footprint``
    (``[length, width]`` [m], default ``[2b, 2.2b]``) and ``n_substeps`` (default 10).
    """

    name = "pymunk"
    state_dim = STATE_DIM
    State = PymunkState
    options: ClassVar[dict[str, Any]] = {
        "grip": 1.0,
        "obstacles": None,
        "arena": DEFAULT_ARENA,
        "footprint": None,
    }

    event_names: ClassVar[tuple[str, ...]] = ("collision",)

    def __init__(self, n_substeps: int | None = None, **options: Any) -> None:
        super().__init__(n_substeps, **options)
        self.grip = positive("grip (µ_f)", self.config["grip"])
        self.obstacles = parse_obstacles(self.config["obstacles"])
        self.arena = parse_arena(self.config["arena"])
        fp = self.config["footprint"]
        #: the collision box ``(length, width)`` [m], or None for the robot's default
        self.footprint: tuple[float, float] | None = None if fp is None else footprint_size(fp, 1.0)
        #: call pymunk's C functions directly (False: its public API; same numbers, slower)
        self.fast = True
        # caches (rebuilt on demand, dropped by pickling): one world per row, and a scratch
        # world for the start-overlap test of initial_state
        self._worlds: list[_World] = []
        self._scratch: _World | None = None
        self._robot_cache: tuple[Any, Any] = (None, None)

    def n_substeps(self, robot: Robot) -> int:
        """``fixed_substeps``, or :data:`DEFAULT_SUBSTEPS` (for every robot)."""
        return DEFAULT_SUBSTEPS if self.fixed_substeps is None else self.fixed_substeps

    # -- pickling: the engine is rebuilt on demand ------------------------------------------
    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["_worlds"] = []
        state["_scratch"] = None
        state["_robot_cache"] = (None, None)
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)

    def _params(self, robot: Robot, i: int) -> Row:
        if robot is self._robot_cache[0] and not isinstance(robot.mass, np.ndarray):
            return self._robot_cache[1]
        p = row_params(robot, i)
        if not isinstance(robot.mass, np.ndarray):  # a RobotParams: one robot on every row
            self._robot_cache = (robot, p)
        return p

    def _size(self, p: Row) -> tuple[float, float]:
        return self.footprint if self.footprint is not None else footprint_size(None, p.half_track)

    def _world(self, i: int, p: Row) -> _World:
        while len(self._worlds) <= i:
            self._worlds.append(_World(self.arena, self.obstacles))
        w = self._worlds[i]
        w.set_robot(p, self._size(p))
        return w

    # -- plant API ------------------------------------------------------------------------
    def initial_state(
        self, pose: np.ndarray, velocity: np.ndarray, robot: Robot
    ) -> tuple[np.ndarray, Events]:
        """State rows and ``{"collision": (N,) bool}``: the start poses that overlap a wall or
        an obstacle (each row tested in the scratch world, whatever its index)."""
        s = initial_state(pose, velocity)
        if self._scratch is None:
            self._scratch = _World(self.arena, self.obstacles)
        wld = self._scratch
        flags = np.zeros(s.shape[0], dtype=bool)
        for i in range(s.shape[0]):
            p = self._params(robot, i)
            wld.set_robot(p, self._size(p))
            self._place(wld, tuple(s[i].tolist()), p)
            flags[i] = wld.overlaps()
        return s, {"collision": flags}

    def _place(self, wld: _World, s: tuple[float, ...], p: Row) -> None:
        """Overwrite the chassis from the state row (the plant is a function of the state)."""
        body = wld.body
        assert body is not None
        th, u, w, om = s[TH], s[U], s[WLAT], s[OM]
        c, sn = math.cos(th), math.sin(th)
        wa = w + p.com_offset * om  # lateral velocity of the centre of mass
        vel = (c * u - sn * wa, sn * u + c * wa)
        # angle first: setting it rotates the body about its centre of mass
        if _lib is not None and self.fast:
            cb = body._body
            _lib.cpBodySetAngle(cb, th)
            _lib.cpBodySetPosition(cb, (s[X], s[Y]))
            _lib.cpBodySetVelocity(cb, vel)
            _lib.cpBodySetAngularVelocity(cb, om)
        else:
            body.angle = th
            body.position = (s[X], s[Y])
            body.velocity = vel
            body.angular_velocity = om

    def _step_row(
        self, i: int, s: ScalarState, inputs: Inputs, p: Row, dt: float, n_sub: int
    ) -> tuple[ScalarState, bool]:
        """Row ``i``'s step in its own world: the ``inputs`` (torques saturated, and the
        disturbance ``(d_v, d_ω)``) held over ``n_sub`` substeps; the new state and whether the
        robot touched anything."""
        wld = self._world(i, p)
        body = wld.body
        assert body is not None
        self._place(wld, s, p)
        h = dt / n_sub
        j_max = self.grip * p.mass * _G * h
        r, b, a = p.wheel_radius, p.half_track, p.com_offset
        u, w, om = s[U], s[WLAT], s[OM]
        phr, phl = s[PHR], s[PHL]
        wld.touched = False
        fast = _lib is not None and self.fast
        if fast:
            cb, cs = body._body, wld.space._space
            step, get_v, set_v = _lib.cpSpaceStep, _lib.cpBodyGetVelocity, _lib.cpBodySetVelocity
            get_om, set_om = _lib.cpBodyGetAngularVelocity, _lib.cpBodySetAngularVelocity
            get_th = _lib.cpBodyGetAngle
        th = s[TH]
        for _ in range(n_sub):
            om_r = (u + b * om) / r  # wheel spins (rolling holds at the start of a substep)
            om_l = (u - b * om) / r
            th0 = th
            if fast:
                step(cs, h)
                v = get_v(cb)
                vx, vy = v.x, v.y
                om = get_om(cb)
                th = get_th(cb)
            else:
                wld.space.step(h)
                vx, vy = body.velocity
                om = body.angular_velocity
                th = body.angle
            phr += h * om_r
            phl += h * om_l
            c, sn = math.cos(th), math.sin(th)
            u = c * vx + sn * vy
            w = -sn * vx + c * vy - a * om  # lateral velocity of P0
            tilt = 0.5 * (th - th0)  # the axle at mid-substep, seen from its end pose
            u, w, om = contact_impulse((u, w, om), (om_r, om_l), inputs, p, j_max, h, tilt)
            wa = w + a * om
            if fast:
                set_v(cb, (c * u - sn * wa, sn * u + c * wa))
                set_om(cb, om)
            else:
                body.velocity = (c * u - sn * wa, sn * u + c * wa)
                body.angular_velocity = om
        x, y = body.position
        touched = wld.touched
        if touched:
            wld.forget_contacts()
        return (float(x), float(y), float(body.angle), phr, phl, u, w, om), touched

    def _advance(
        self, state: Rows, tau: Rows, disturbance: Rows, robot: Robot, dt: float, n_sub: int
    ) -> BatchStep:
        n = state.shape[0]
        out = np.empty_like(state)
        flags = np.zeros(n, dtype=bool)
        for i in range(n):
            p = self._params(robot, i)
            inputs = Inputs(
                float(tau[i, 0]),
                float(tau[i, 1]),
                float(disturbance[i, 0]),
                float(disturbance[i, 1]),
            )
            row, flags[i] = self._step_row(i, tuple(state[i].tolist()), inputs, p, dt, n_sub)
            out[i] = row
        return out, {"collision": flags}

    def observe(self, state: np.ndarray, robot: Robot) -> dict[str, np.ndarray]:
        u, w, om = state[:, U], state[:, WLAT], state[:, OM]
        om_r, om_l = rigid.wheel_speeds(u, om, robot)
        z = np.zeros_like(u)
        return measured(u, om, om_r, om_l, np.stack([w, z, z], axis=-1))

    def _advance_scalar(
        self, s: ScalarState, tau: Pair, disturbance: Pair, robot: Robot, dt: float, n_sub: int
    ) -> ScalarStep:
        p = self._params(robot, 0)
        inputs = Inputs(tau[0], tau[1], disturbance[0], disturbance[1])
        out, touched = self._step_row(0, s, inputs, p, dt, n_sub)
        return PymunkState._make(out), {"collision": touched}

    def observe_scalar(self, s: tuple[float, ...], robot: Robot) -> tuple[float, ...]:
        u, om = s[U], s[OM]
        om_r, om_l = rigid.wheel_speeds(u, om, robot)
        return (u, om, om_r, om_l, s[WLAT], 0.0, 0.0)
