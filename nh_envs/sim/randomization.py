"""Domain randomization: the env's ``randomize={...}`` kwarg.

``gym.make("nh_envs/Tracking-v0", randomize={...})`` draws, at every ``reset``, one episode from
stated ranges, on the env's seeded generator (``env.np_random``) in a fixed order, so the same
seed gives the same episodes. Every key is optional; a key that is absent keeps the env's own
setting. The kwarg is flat JSON (lists for ranges), so configs and cards can store it.

Keys (a range is ``[lo, hi]``, drawn uniformly unless stated otherwise)

    reference        list of families drawn uniformly per episode: ``random_spline``,
                     ``circle``, ``lemniscate``, ``figure_eight``, ``sine``, ``line``
                     (tracking only)
    speed            mean reference speed [m/s] (every family; the lemniscates' period is set
                     so that their mean speed is the drawn one)
    radius           circle radius [m]; the sense of rotation is drawn too (ccw or cw)
    scale            lemniscate / figure-eight half-width [m]
    extent           random-spline extent [m]
    spline_seed      ``[lo, hi)`` integer seeds of the random splines (default
                     ``[10000, 2**31 - 1)``: evaluation scenarios use seeds below
                     :data:`HELD_OUT_SPLINE_SEEDS`, so training never sees them)
    amplitude        sine amplitude [m]
    init_position    half-width of the uniform start offset in x, y [m] (drawn per episode
                     from this range, then the offset from it)
    init_heading     half-width of the uniform start offset in θ [rad] (likewise)
    mass, inertia, wheel_radius, half_track
                     factors on the *true* robot (the plant's), e.g. ``mass: [1, 1.5]`` for a
                     payload up to +50 %; the nominal robot that controllers believe stays the
                     env's ``robot``
    payload          one factor applied to mass *and* inertia together (a carried load);
                     multiplies ``mass`` / ``inertia`` if those are given too
    viscous_friction true per-wheel shaft friction c_v [N m s]
    coulomb_friction true per-wheel Coulomb friction c_c [N m]
    plant            list of plant names drawn uniformly (e.g. ``["rigid", "flexible"]``)
    epsilon          ε of the flexible plant, drawn **log-uniformly** (``lo > 0``)
    grip             grip factor of the flexible plant (0 < lo <= hi <= 1)
    disturbance      ``[lo, hi]`` scale of the disturbance level: every episode draws a
                     factor ``k`` and a band-limited noise disturbance (``kind="noise"``)
                     with amplitudes ``k · disturbance_amplitude``
    disturbance_amplitude
                     the ``(d_v [N], d_ω [N m])`` amplitude at ``k = 1`` (default (5, 0.5))

The draw order is fixed (the order of the keys above); absent keys draw nothing. An episode
with ``reference`` drawn builds a new reference (and task); the other keys change the plant's
truth, the plant options (the plant is rebuilt only when they change), the disturbance and the
start offset. Unknown keys raise ``TypeError``; invalid ranges ``ValueError`` naming the key.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import TYPE_CHECKING, Any

import numpy as np

from ..dynamics.disturbance import DisturbanceSpec
from ..params import RobotParams
from ..references import REFERENCES, FigureEight, Lemniscate, make_reference
from ..validation import InvalidTypeError, integer, known_keys, pair
from .tasks import Task, TrackingTask

if TYPE_CHECKING:  # pragma: no cover
    from .config import EnvConfig

__all__ = ["Randomization", "Randomizer", "EpisodeDraw", "HELD_OUT_SPLINE_SEEDS", "FAMILIES"]

#: random-spline seeds below this are reserved for evaluation scenarios
HELD_OUT_SPLINE_SEEDS = 10_000
#: reference families the randomizer can draw
FAMILIES = ("random_spline", "circle", "lemniscate", "figure_eight", "sine", "line")
_FACTOR_KEYS = ("mass", "inertia", "wheel_radius", "half_track")
Range = tuple[float, float]


def _range(key: str, value: Any, *, positive: bool = False, nonneg: bool = False) -> Range:
    name = f"randomize[{key!r}]"
    lo, hi = pair(name, value, broadcast=True, what="[lo, hi]")
    if lo > hi:
        raise ValueError(f"{name} must have lo <= hi, got {value!r}")
    if positive and lo <= 0:
        raise ValueError(f"{name} must be > 0, got {value!r}")
    if nonneg and lo < 0:
        raise ValueError(f"{name} must be >= 0, got {value!r}")
    return lo, hi


def _names(key: str, value: Any) -> tuple[str, ...]:
    """A name or a list of names (strings) as a tuple."""
    items = (value,) if isinstance(value, str) else value
    if not isinstance(items, (list, tuple)) or not all(isinstance(v, str) for v in items):
        raise InvalidTypeError(
            f"randomize[{key!r}] must be a name or a list of names, got {value!r}"
        )
    return tuple(items)


def _choices(key: str, value: Any, valid: list[str]) -> tuple[str, ...]:
    """A non-empty name or list of names, each one of ``valid``, as a tuple."""
    names = _names(key, value)
    if not names or sorted(set(names) - set(valid)):
        raise ValueError(f"randomize[{key!r}] must be a non-empty list of {valid}, got {value!r}")
    return names


@dataclass(frozen=True, slots=True)
class Randomization:
    """The validated ranges of ``randomize=`` (module docstring); ``None``: not randomized."""

    reference: tuple[str, ...] | None = None  # families drawn uniformly
    speed: Range | None = None  # mean reference speed [m/s]
    radius: Range | None = None  # circle radius [m]
    scale: Range | None = None  # lemniscate / figure-eight half-width [m]
    extent: Range | None = None  # random-spline extent [m]
    spline_seed: tuple[int, int] = (HELD_OUT_SPLINE_SEEDS, 2**31 - 1)  # [lo, hi) spline seeds
    amplitude: Range | None = None  # sine amplitude [m]
    init_position: Range | None = None  # start-offset half-width in x, y [m]
    init_heading: Range | None = None  # start-offset half-width in θ [rad]
    mass: Range | None = None  # factor on the true mass [-]
    inertia: Range | None = None  # factor on the true yaw inertia [-]
    wheel_radius: Range | None = None  # factor on the true wheel radius [-]
    half_track: Range | None = None  # factor on the true half track [-]
    payload: Range | None = None  # one factor on true mass and inertia [-]
    viscous_friction: Range | None = None  # true c_v [N m s]
    coulomb_friction: Range | None = None  # true c_c [N m]
    plant: tuple[str, ...] | None = None  # plant names drawn uniformly
    epsilon: Range | None = None  # flexible-plant ε, log-uniform [-]
    grip: Range | None = None  # flexible-plant grip factor [-]
    disturbance: Range | None = None  # disturbance level factor k [-]
    disturbance_amplitude: Range = (5.0, 0.5)  # (d_v [N], d_ω [N m]) at k = 1

    def __post_init__(self) -> None:
        s = object.__setattr__
        if self.reference is not None:
            s(self, "reference", _choices("reference", self.reference, list(FAMILIES)))
        for key in (
            "speed",
            "radius",
            "scale",
            "extent",
            "mass",
            "inertia",
            "wheel_radius",
            "half_track",
            "payload",
            "epsilon",
        ):
            if getattr(self, key) is not None:
                s(self, key, _range(key, getattr(self, key), positive=True))
        for key in (
            "amplitude",
            "init_position",
            "init_heading",
            "viscous_friction",
            "coulomb_friction",
            "disturbance",
        ):
            if getattr(self, key) is not None:
                s(self, key, _range(key, getattr(self, key), nonneg=True))
        if self.grip is not None:
            g = _range("grip", self.grip, positive=True)
            if g[1] > 1.0:
                raise ValueError(f"randomize['grip'] must lie in (0, 1], got {self.grip!r}")
            s(self, "grip", g)
        amp = pair(
            "randomize['disturbance_amplitude']",
            self.disturbance_amplitude,
            lo=0.0,
            what="(d_v [N], d_ω [N m])",
        )
        s(self, "disturbance_amplitude", amp)
        seeds = self.spline_seed
        if not (isinstance(seeds, (list, tuple)) and len(seeds) == 2):
            raise ValueError(f"randomize['spline_seed'] must be [lo, hi) integers, got {seeds!r}")
        lo_seed = integer("randomize['spline_seed'][0]", seeds[0], lo=0)
        hi_seed = integer("randomize['spline_seed'][1]", seeds[1], lo=lo_seed + 1, hi=2**63 - 1)
        s(self, "spline_seed", (lo_seed, hi_seed))
        if self.plant is not None:
            from ..dynamics import PLANTS

            s(self, "plant", _choices("plant", self.plant, sorted(PLANTS)))

    @classmethod
    def from_kwarg(cls, value: Mapping[str, Any] | Randomization) -> Randomization:
        if isinstance(value, Randomization):
            return value
        if not isinstance(value, Mapping):
            raise InvalidTypeError(f"randomize must be a dict of ranges, got {value!r}")
        return cls(**known_keys("randomize", value, [f.name for f in fields(cls)]))

    def to_dict(self) -> dict[str, Any]:
        """The JSON form (only the keys that are set, ranges as lists)."""
        out: dict[str, Any] = {}
        for f in fields(self):
            v = getattr(self, f.name)
            if v is None or v == f.default:
                continue
            out[f.name] = list(v) if isinstance(v, tuple) else v
        return out


@dataclass(frozen=True)
class EpisodeDraw:
    """One draw: what :func:`nh_envs.sim.episode.new_episode` applies on top of the env's config."""

    task: Task  # the episode's task (a new reference when ``reference`` is randomized)
    factors: tuple[tuple[str, float], ...] = ()  # true robot = nominal × these (after mismatch)
    friction: tuple[float | None, float | None] = (None, None)  # true (c_v, c_c), None: keep
    plant: str | None = None  # plant name (None: the env's)
    plant_options: tuple[tuple[str, Any], ...] = ()  # options overriding the env's
    disturbance: DisturbanceSpec | None = None  # None: the env's disturbance
    init_position: float | None = None  # start-offset half-width [m] (None: the env's)
    init_heading: float | None = None  # start-offset half-width [rad] (None: the env's)

    def true_robot(self, robot: RobotParams) -> RobotParams:
        """The episode's true robot: ``robot`` (the env's) scaled and with the drawn friction."""
        if self.factors:
            robot = robot.scaled(**dict(self.factors))
        fr = {
            k: v
            for k, v in zip(("viscous_friction", "coulomb_friction"), self.friction)
            if v is not None
        }
        return robot.replace(**fr) if fr else robot

    def plant_key(self, config: EnvConfig) -> tuple[str, tuple[tuple[str, Any], ...]]:
        """``(plant name, options)`` of the episode: the env's options, then the draw's (a
        drawn plant other than the env's takes the draw's options alone)."""
        if self.plant is None or self.plant == config.plant:
            merged = {**dict(config.plant_options), **dict(self.plant_options)}
            return config.plant, tuple(sorted(merged.items()))
        return self.plant, tuple(sorted(self.plant_options))


def _within(key: str, rg: Range | None, lo: float, hi: float, what: str = "") -> None:
    if rg is not None and not (lo <= rg[0] and rg[1] <= hi):
        raise ValueError(f"randomize[{key!r}] must lie in [{lo:g}, {hi:g}]{what}, got {list(rg)!r}")


def _check_draws(r: Randomization, config: EnvConfig) -> None:
    """Refuse at construction ranges whose draws an episode would refuse at reset: every
    range lies within the accepted values of what it draws (the plant's ε and grip, the robot
    fields, the start offsets, the disturbance bound, the references' parameters)."""
    from ..dynamics.flexible.model import EPSILON_RANGE, GRIP_RANGE
    from ..references._common import LENGTH_RANGE, PERIOD_RANGE, SPEED_RANGE
    from .config import MAX_START_OFFSET

    _within("epsilon", r.epsilon, *EPSILON_RANGE)
    _within("grip", r.grip, GRIP_RANGE[0], 1.0)
    _within("init_position", r.init_position, 0.0, MAX_START_OFFSET)
    _within("init_heading", r.init_heading, 0.0, MAX_START_OFFSET)
    _within("speed", r.speed, *SPEED_RANGE, " m/s (the references' speeds)")
    for key in ("radius", "scale", "extent"):
        _within(key, getattr(r, key), *LENGTH_RANGE, " m")
    _within("amplitude", r.amplitude, 0.0, LENGTH_RANGE[1], " m")
    if r.reference is not None and r.speed is not None:  # a lemniscate's period follows
        for family in ("lemniscate", "figure_eight"):
            if family not in r.reference:
                continue
            default = 1.0 if family == "lemniscate" else 1.5
            s_lo, s_hi = r.scale or (default, default)
            lap = _unit_lap_length(family)
            periods = (s_lo * lap / r.speed[1], s_hi * lap / r.speed[0])
            if periods[0] < PERIOD_RANGE[0] or periods[1] > PERIOD_RANGE[1]:
                raise ValueError(
                    f"randomize['speed'] and ['scale'] give {family} lap times "
                    f"{periods[0]:.3g}-{periods[1]:.3g} s outside [{PERIOD_RANGE[0]:g}, "
                    f"{PERIOD_RANGE[1]:g}] s"
                )
    if r.disturbance is not None:
        a = r.disturbance_amplitude
        try:
            DisturbanceSpec(
                kind="noise", amplitude=(r.disturbance[1] * a[0], r.disturbance[1] * a[1])
            )
        except ValueError as exc:
            raise ValueError(
                f"randomize['disturbance'] x ['disturbance_amplitude']: {exc}"
            ) from None
    # the robot fields: each is the env's true value times a product of factors (or a drawn
    # friction), so the two corners of the ranges hold its extremes
    base = config.true_robot()
    for corner in (0, 1):
        factors: dict[str, float] = {}
        for key in _FACTOR_KEYS:
            rg = getattr(r, key)
            if rg is not None:
                factors[key] = rg[corner]
        if r.payload is not None:
            factors["mass"] = factors.get("mass", 1.0) * r.payload[corner]
            factors["inertia"] = factors.get("inertia", 1.0) * r.payload[corner]
        draw = EpisodeDraw(
            task=TrackingTask(make_reference("line")),
            factors=tuple(sorted(factors.items())),
            friction=(
                None if r.viscous_friction is None else r.viscous_friction[corner],
                None if r.coulomb_friction is None else r.coulomb_friction[corner],
            ),
        )
        try:
            draw.true_robot(base)
        except ValueError as exc:
            which = "lower" if corner == 0 else "upper"
            raise ValueError(f"randomize: the {which} ends of the ranges give {exc}") from None


@functools.lru_cache(maxsize=8)
def _unit_lap_length(family: str) -> float:
    """Lap length of a lemniscate family at scale 1 [m] (numerical, 4096 chords)."""
    cls = Lemniscate if family == "lemniscate" else FigureEight
    ref = cls(scale=1.0, period=1.0)
    t = np.linspace(0.0, 1.0, 4097)
    x, y = ref.position(t, np)
    return float(np.sum(np.hypot(np.diff(x), np.diff(y))))


class Randomizer:
    """Draws :class:`EpisodeDraw` from a :class:`Randomization` (the env calls it at reset)."""

    def __init__(self, ranges: Randomization, config: EnvConfig) -> None:
        self.ranges = ranges
        self.config = config
        r = ranges
        if r.reference is not None and config.task != "tracking":
            raise ValueError(
                f"randomize['reference'] applies to the tracking task, not {config.task!r}"
            )
        plants = r.plant or (config.plant,)
        if (r.epsilon is not None or r.grip is not None) and "flexible" not in plants:
            raise ValueError(
                "randomize['epsilon'] / ['grip'] need the flexible plant: make the env with "
                "plant='flexible' or add 'flexible' to randomize['plant']"
            )
        _check_draws(r, config)

    @classmethod
    def from_kwarg(cls, value: Mapping[str, Any] | Randomization, config: EnvConfig) -> Randomizer:
        return cls(Randomization.from_kwarg(value), config)

    def to_dict(self) -> dict[str, Any]:
        return self.ranges.to_dict()

    # -- drawing ----------------------------------------------------------------------
    def sample(self, rng: np.random.Generator, task: Task) -> EpisodeDraw:
        """One episode's draw, every number from ``rng`` in the fixed order of the docstring
        (``task``: the env's current task; a drawn reference replaces it)."""
        r = self.ranges

        def u(rg: Range | None) -> float | None:
            return None if rg is None else float(rng.uniform(rg[0], rg[1]))

        if r.reference is not None:
            task = self._draw_task(rng, task.max_error)
        init_position = u(r.init_position)
        init_heading = u(r.init_heading)
        factors: dict[str, float] = {}
        for key in _FACTOR_KEYS:
            f = u(getattr(r, key))
            if f is not None:
                factors[key] = f
        pay = u(r.payload)
        if pay is not None:
            factors["mass"] = factors.get("mass", 1.0) * pay
            factors["inertia"] = factors.get("inertia", 1.0) * pay
        friction = (u(r.viscous_friction), u(r.coulomb_friction))
        plant = None
        if r.plant is not None:
            plant = r.plant[int(rng.integers(len(r.plant)))]
        opts: list[tuple[str, Any]] = []
        if r.epsilon is not None:
            lo, hi = math.log(r.epsilon[0]), math.log(r.epsilon[1])
            opts.append(("epsilon", float(math.exp(rng.uniform(lo, hi)))))
        g = u(r.grip)
        if g is not None:
            opts.append(("grip", g))
        if (plant or self.config.plant) != "flexible":
            opts = []  # drawn (fixed order) but meaningless on a rigid plant
        dist = None
        k = u(r.disturbance)
        if k is not None:
            a = r.disturbance_amplitude
            dist = DisturbanceSpec(kind="noise", amplitude=(k * a[0], k * a[1]))
        return EpisodeDraw(
            task=task,
            factors=tuple(sorted(factors.items())),
            friction=friction,
            plant=plant,
            plant_options=tuple(opts),
            disturbance=dist,
            init_position=init_position,
            init_heading=init_heading,
        )

    def _draw_task(self, rng: np.random.Generator, max_error: float) -> Task:
        r = self.ranges
        assert r.reference is not None
        family = r.reference[int(rng.integers(len(r.reference)))]
        speed = float(rng.uniform(*r.speed)) if r.speed is not None else None
        kw: dict[str, Any] = {}
        if family == "random_spline":
            kw["seed"] = int(rng.integers(r.spline_seed[0], r.spline_seed[1]))
            if r.extent is not None:
                kw["extent"] = float(rng.uniform(*r.extent))
            if speed is not None:
                kw["speed"] = speed
        elif family == "circle":
            if r.radius is not None:
                kw["radius"] = float(rng.uniform(*r.radius))
            kw["ccw"] = bool(rng.random() < 0.5)
            if speed is not None:
                kw["speed"] = speed
        elif family in ("lemniscate", "figure_eight"):
            scale = (
                float(rng.uniform(*r.scale))
                if r.scale is not None
                else (1.0 if family == "lemniscate" else 1.5)
            )
            kw["scale"] = scale
            if speed is not None:
                kw["period"] = scale * _unit_lap_length(family) / speed
        elif family == "sine":
            if r.amplitude is not None:
                kw["amplitude"] = float(rng.uniform(*r.amplitude))
            if speed is not None:
                kw["speed"] = speed
        elif family == "line" and speed is not None:
            kw["speed"] = speed
        assert family in REFERENCES
        ref = make_reference(family, **kw)
        return TrackingTask(ref, max_error=max_error)
