"""Scenario suites: data, one row per scenario (docs/benchmarks.md, "The scenario suite").

A :class:`Scenario` is an env id, its kwargs (plant, robot, reference, ε, grip, friction,
disturbance, the mismatch between the controllers' nominal model and the plant, noise,
duration) and the seeds it is evaluated on. Suites:

* ``default``: every paper experiment of docs/controllers.md (their preset ids), the rigid
  references (circle, lemniscate, figure-eight, held-out random splines), the flexible plant at
  ε ∈ {1e-4, 1e-3, 1e-2} with and without low grip, +50 % payload, wheel radius and half-track
  off by 10 %, bounded disturbance torques, friction, measurement noise, the ``actuation``
  group (actuator delay, a halved true torque limit, × 2 payload, grip 0.3 at ε = 1e-2, ten
  times the pose noise: what the papers' laws do not model), path following,
  parking and the pymunk plant (:data:`PYMUNK_SCENARIOS`). ``make bench`` runs it.
* ``smoke``: a short subset for CI (seconds per policy).

**Seeds.** Evaluation seeds are >= :data:`nh_envs.evaluation.EVAL_SEED_BASE` (1000);
random-spline references use shapes seeded >= 9000. Seeds below 1000 are for tuning and
training: never the seeds evaluated.

Values the papers leave out (speeds, grip µ_f, disturbance levels) are chosen once here and
never tuned per policy. A suite can also be a YAML or JSON file: a list of rows with the
fields of :class:`Scenario` (``name``, ``env_id``, ``env_kwargs``, ``seeds``, ``group``,
``description``), or a mapping with a ``scenarios`` list.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from ..evaluation import EVAL_SEED_BASE
from ..validation import file_name

__all__ = [
    "Scenario",
    "SUITES",
    "EVAL_SEED_BASE",
    "PYMUNK_SCENARIOS",
    "get_suite",
    "load_suite",
    "suite_names",
    "validate_suite",
]

_SEEDS3 = (1000, 1001, 1002)
_FIELDS = ("name", "env_id", "env_kwargs", "seeds", "group", "description")


@dataclass(frozen=True)
class Scenario:
    """One row of a suite: an env id, its kwargs and the evaluation seeds."""

    name: str
    env_id: str
    env_kwargs: Mapping[str, Any] = field(default_factory=dict)
    seeds: tuple[int, ...] = _SEEDS3
    group: str = ""
    description: str = ""

    def __post_init__(self) -> None:
        file_name("scenario name", self.name)  # it names files (plots/<name>.png)
        if not isinstance(self.env_kwargs, Mapping):
            raise ValueError(
                f"scenario {self.name!r}: env_kwargs must be a mapping, got {self.env_kwargs!r}"
            )
        seeds = tuple(self.seeds)
        if not seeds or not all(isinstance(s, int) and not isinstance(s, bool) for s in seeds):
            raise ValueError(
                f"scenario {self.name!r}: seeds must be a non-empty list of integers, "
                f"got {self.seeds!r}"
            )
        negative = [s for s in seeds if s < 0]
        if negative:
            raise ValueError(
                f"scenario {self.name!r}: seeds must be integers >= 0 (numpy's and gymnasium's "
                f"seeds), got {negative}"
            )
        if len(set(seeds)) != len(seeds):
            raise ValueError(f"scenario {self.name!r}: seeds repeat: {list(seeds)}")
        object.__setattr__(self, "seeds", seeds)
        object.__setattr__(self, "env_kwargs", dict(self.env_kwargs))

    @property
    def duration(self) -> float | None:
        d = self.env_kwargs.get("duration")
        return None if d is None else float(d)

    def to_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "env_id": self.env_id,
            "env_kwargs": dict(self.env_kwargs),
            "seeds": list(self.seeds),
            "group": self.group,
            "description": self.description,
        }


_T = "nh_envs/Tracking-v0"
_P = "nh_envs/PathFollowing-v0"
_K = "nh_envs/Parking-v0"
_LEM = {"reference": "lemniscate", "scale": 1.5, "period": 30.0}  # peak speed ≈ 0.5 m/s
_CIRCLE = {"reference": "circle", "radius": 1.0, "speed": 0.5}
_D = 20.0  # [s] duration of the generic rows (1000 control steps at dt = 0.02)

#: the experiments of the four papers (docs/controllers.md, last table), through their preset ids
PAPER_SCENARIOS: list[Scenario] = [
    # fixed start, deterministic disturbance: every seed gives the same episode, so one seed
    Scenario(
        "dong_xu_circle",
        "nh_envs/DongXu2001-v0",
        {},
        (1000,),
        "paper",
        "Dong & Xu (2001), §IV: adaptive chained form, circle r = 2, ω = 1, dt = 1 ms",
    ),
    Scenario(
        "fierro_line",
        "nh_envs/FierroLewis1997Line-v0",
        {},
        (1000,),
        "paper",
        "Fierro & Lewis (1997), §5.3: line with friction and a bounded disturbance",
    ),
    Scenario(
        "fierro_vertical",
        "nh_envs/FierroLewis1997Vertical-v0",
        {},
        (1000,),
        "paper",
        "Fierro & Lewis (1997), §5.1: vertical line from (2, 2, 0), forward/backward manoeuvres",
    ),
    Scenario(
        "fierro_parking",
        "nh_envs/FierroLewis1997Parking-v0",
        {},
        (1000,),
        "paper",
        "Fierro & Lewis (1997), §5.2: point stabilisation at the origin from (−1, 1, 0)",
    ),
    # measurement noise / a random start offset: seeds differ
    Scenario(
        "lang_ekf",
        "nh_envs/Lang2013EKF-v0",
        {},
        _SEEDS3,
        "paper",
        "Lang (2013): P3-AT with nominal r, b off by 10 %, EKF calibration",
    ),
    Scenario(
        "slip_lemniscate",
        "nh_envs/SlipLemniscate2021-v0",
        {},
        _SEEDS3,
        "paper",
        "LAJD (2021), §4: flexible plant ε = 3e-5, lemniscate path at a rising speed",
    ),
    Scenario(
        "slip_lemniscate_eps0",
        "nh_envs/SlipLemniscate2021-v0",
        {"epsilon": 0.0},
        _SEEDS3,
        "paper",
        "LAJD (2021), §4's rigid twin: the same preset at ε = 0",
    ),
]

#: tracking on the rigid plant, nominal parameters
REFERENCE_SCENARIOS: list[Scenario] = [
    Scenario(
        "circle",
        _T,
        {**_CIRCLE, "duration": _D},
        group="reference",
        description="circle r = 1 m at 0.5 m/s",
    ),
    Scenario(
        "lemniscate",
        _T,
        {**_LEM, "duration": _D},
        group="reference",
        description="lemniscate of Gerono, scale 1.5 m, period 30 s",
    ),
    Scenario(
        "figure_eight",
        _T,
        {"reference": "figure_eight", "scale": 1.5, "period": 30.0, "duration": _D},
        group="reference",
        description="lemniscate of Bernoulli, scale 1.5 m, period 30 s",
    ),
    Scenario(
        "spline_9001",
        _T,
        {"reference": "random_spline", "seed": 9001, "speed": 0.5, "duration": _D},
        group="reference",
        description="held-out random spline (shape seed 9001)",
    ),
    Scenario(
        "spline_9002",
        _T,
        {"reference": "random_spline", "seed": 9002, "speed": 0.5, "duration": _D},
        group="reference",
        description="held-out random spline (shape seed 9002)",
    ),
]

_LOW_GRIP = 0.3  # µ_f of the low-grip rows (a wet floor)
_FAST_LEM = {"reference": "lemniscate", "scale": 1.5, "period": 15.0}  # peak ≈ 1 m/s

#: the flexible (ε-slip) plant: ε sweep, with and without the friction limit
SLIP_SCENARIOS: list[Scenario] = [
    *(
        Scenario(
            f"flex_eps{tag}",
            _T,
            {**_FAST_LEM, "plant": "flexible", "epsilon": eps, "duration": _D},
            group="slip",
            description=f"flexible plant ε = {eps:g}, lemniscate at ≈ 1 m/s peak",
        )
        for tag, eps in (("1e-4", 1e-4), ("1e-3", 1e-3), ("1e-2", 1e-2))
    ),
    Scenario(
        "slip_lemniscate_eps1e-2",
        "nh_envs/SlipLemniscate2021-v0",
        {"epsilon": 1e-2},
        _SEEDS3,
        "slip",
        "LAJD (2021), §4's path following at ε = 1e-2 (slip-aware law's regime)",
    ),
    *(
        Scenario(
            f"flex_eps{tag}_lowgrip",
            _T,
            {**_FAST_LEM, "plant": "flexible", "epsilon": eps, "grip": _LOW_GRIP, "duration": _D},
            group="slip",
            description=f"flexible plant ε = {eps:g}, low grip µ_f = {_LOW_GRIP}",
        )
        for tag, eps in (("1e-4", 1e-4), ("1e-3", 1e-3), ("1e-2", 1e-2))
    ),
]

#: the plant differs from the controllers' nominal model (true = nominal × factor)
MISMATCH_SCENARIOS: list[Scenario] = [
    Scenario(
        "payload_circle",
        _T,
        {**_CIRCLE, "mismatch": {"mass": 1.5, "inertia": 1.5}, "duration": _D},
        group="payload",
        description="+50 % mass and inertia the nominal model does not know",
    ),
    Scenario(
        "payload_lemniscate",
        _T,
        {**_LEM, "mismatch": {"mass": 1.5, "inertia": 1.5}, "duration": _D},
        group="payload",
        description="+50 % mass and inertia the nominal model does not know",
    ),
    Scenario(
        "geometry_lemniscate",
        _T,
        {**_LEM, "mismatch": {"wheel_radius": 1.1, "half_track": 1.1}, "duration": _D},
        group="geometry",
        description="true wheel radius and half-track 10 % above nominal",
    ),
    Scenario(
        "geometry_circle",
        _T,
        {**_CIRCLE, "mismatch": {"wheel_radius": 0.9, "half_track": 1.1}, "duration": _D},
        group="geometry",
        description="true wheel radius 10 % below, half-track 10 % above nominal",
    ),
]

#: disturbance torques, shaft friction and measurement noise
DISTURBANCE_SCENARIOS: list[Scenario] = [
    Scenario(
        "disturbance_sine",
        _T,
        {
            **_LEM,
            "disturbance": {
                "kind": "sinusoid",
                "amplitude": [1.0, 0.5],
                "frequency": [2.0, 3.0],
                "phase": [0.0, math.pi / 2],
            },
            "duration": _D,
        },
        group="disturbance",
        description="d_v = 1.0 sin 2t N, d_ω = 0.5 cos 3t N m (Fierro & Lewis (1997)'s τ_d)",
    ),
    Scenario(
        "disturbance_noise",
        _T,
        {**_CIRCLE, "disturbance": {"kind": "noise", "amplitude": [1.0, 0.3]}, "duration": _D},
        group="disturbance",
        description="band-limited noise torques, |d_v| ≤ 1 N, |d_ω| ≤ 0.3 N m",
    ),
    Scenario(
        "friction_lemniscate",
        _T,
        {**_LEM, "friction": {"viscous": 0.02, "coulomb": 0.1}, "duration": _D},
        group="disturbance",
        description="unmodelled shaft friction c_v = 0.02 N m s, c_c = 0.1 N m",
    ),
    Scenario(
        "noise_lemniscate",
        _T,
        {**_LEM, "noise": {"pose": 0.005, "wheel_speeds": 0.05}, "duration": _D},
        group="noise",
        description="measurement noise σ = 5 mm / 5 mrad on the pose, 0.05 rad/s wheels",
    ),
]

#: the actuators and sensors differ from what the papers' laws model (docs/benchmarks.md)
ACTUATION_SCENARIOS: list[Scenario] = [
    Scenario(
        "actuation_delay",
        _T,
        {**_FAST_LEM, "action_delay": True, "duration": _D},
        group="actuation",
        description="one-step actuator delay, lemniscate at ≈ 1 m/s peak",
    ),
    Scenario(
        "actuation_torque_half",
        _T,
        {**_FAST_LEM, "mismatch": {"torque_limit": 0.5}, "duration": _D},
        group="actuation",
        description="the true actuators saturate at half the nominal torque limit",
    ),
    Scenario(
        "actuation_payload2",
        _T,
        {**_LEM, "mismatch": {"mass": 2.0, "inertia": 2.0}, "duration": _D},
        group="actuation",
        description="× 2 mass and inertia the nominal model does not know",
    ),
    Scenario(
        "actuation_grip0.3_eps1e-2",
        _T,
        {**_CIRCLE, "plant": "flexible", "epsilon": 1e-2, "grip": _LOW_GRIP, "duration": _D},
        group="actuation",
        description=f"flexible plant ε = 1e-2, grip µ_f = {_LOW_GRIP}, circle",
    ),
    Scenario(
        "actuation_noise10",
        _T,
        {**_LEM, "noise": {"pose": 0.05, "wheel_speeds": 0.05}, "duration": _D},
        group="actuation",
        description="pose noise ten times noise_lemniscate's (σ = 5 cm / 50 mrad)",
    ),
]

#: path following and parking
TASK_SCENARIOS: list[Scenario] = [
    Scenario(
        "path_lemniscate",
        _P,
        {
            "reference": "lemniscate",
            "scale": 1.5,
            "period": 30.0,
            "path_speed": 0.5,
            "duration": _D,
        },
        group="path",
        description="path following of a lemniscate at 0.5 m/s (|d| and α)",
    ),
    Scenario(
        "path_rising_speed",
        _P,
        {
            "reference": "lemniscate",
            "scale": 1.5,
            "period": 30.0,
            "path_speed": [0.3, 0.9],
            "duration": _D,
        },
        group="path",
        description="path following, speed ramped 0.3 -> 0.9 m/s",
    ),
    Scenario(
        "parking",
        _K,
        {"duration": _D},
        group="parking",
        description="park at the origin from a random pose in a 2 m box",
    ),
]


# ---------------------------------------------------------------------------------------
# PYMUNK SCENARIOS: the pymunk helper adds its rows here (plant="pymunk"); they join the
# default suite automatically. Keep group="pymunk".
# ---------------------------------------------------------------------------------------
def _on_pymunk(sc: Scenario) -> Scenario:
    """The rigid row ``sc`` on the pymunk plant (µ_f = 1): same kwargs and seeds, so the same
    start states; the leaderboard pairs the two rows for the sim-to-sim gap."""
    return Scenario(
        f"pymunk_{sc.name}",
        sc.env_id,
        {**sc.env_kwargs, "plant": "pymunk"},
        sc.seeds,
        "pymunk",
        f"{sc.description}; pymunk plant (sim-to-sim)",
    )


_RIGID_ROWS = {sc.name: sc for sc in (*REFERENCE_SCENARIOS, *TASK_SCENARIOS)}
PYMUNK_SCENARIOS: list[Scenario] = [
    *(
        _on_pymunk(_RIGID_ROWS[n])
        for n in ("circle", "lemniscate", "spline_9001", "path_lemniscate", "parking")
    ),
    Scenario(
        "parking_obstacles",
        "nh_envs/ParkingObstacles-v0",
        {"duration": _D},
        group="pymunk",
        description="park among walls and obstacles (pymunk); a collision fails the episode",
    ),
]
# --- end of the pymunk rows --------------------------------------------------------------

_SMOKE_D = 4.0
SMOKE_SCENARIOS: list[Scenario] = [
    Scenario(
        "smoke_circle",
        _T,
        {**_CIRCLE, "duration": _SMOKE_D},
        (1000, 1001),
        "reference",
        "circle, 4 s",
    ),
    Scenario(
        "smoke_flex",
        _T,
        {**_FAST_LEM, "plant": "flexible", "epsilon": 1e-3, "duration": _SMOKE_D},
        (1000, 1001),
        "slip",
        "flexible ε = 1e-3, 4 s",
    ),
    Scenario(
        "smoke_path",
        _P,
        {
            "reference": "lemniscate",
            "scale": 1.5,
            "period": 30.0,
            "path_speed": 0.5,
            "duration": _SMOKE_D,
        },
        (1000,),
        "path",
        "path following, 4 s",
    ),
    Scenario("smoke_parking", _K, {"duration": _SMOKE_D}, (1000,), "parking", "parking, 4 s"),
]


def _default() -> list[Scenario]:
    return [
        *PAPER_SCENARIOS,
        *REFERENCE_SCENARIOS,
        *SLIP_SCENARIOS,
        *MISMATCH_SCENARIOS,
        *DISTURBANCE_SCENARIOS,
        *ACTUATION_SCENARIOS,
        *TASK_SCENARIOS,
        *PYMUNK_SCENARIOS,
    ]


#: suite name -> a function returning its rows (so PYMUNK_SCENARIOS edits are picked up)
SUITES: dict[str, Any] = {"default": _default, "smoke": lambda: list(SMOKE_SCENARIOS)}


def suite_names() -> list[str]:
    return sorted(SUITES)


def _from_rows(rows: Any, source: str) -> list[Scenario]:
    if isinstance(rows, Mapping):
        if "scenarios" not in rows:
            raise ValueError(f"suite file {source}: a mapping needs a 'scenarios' list")
        rows = rows["scenarios"]
    if not isinstance(rows, Sequence) or isinstance(rows, str) or not rows:
        raise ValueError(f"suite file {source}: expected a non-empty list of scenarios")
    out = []
    for i, row in enumerate(rows):
        if not isinstance(row, Mapping):
            raise ValueError(f"suite file {source}: row {i} is not a mapping: {row!r}")
        unknown = sorted(set(row) - set(_FIELDS))
        if unknown:
            raise ValueError(
                f"suite file {source}: row {i} has unknown field(s) {unknown}; "
                f"valid: {list(_FIELDS)}"
            )
        for req in ("name", "env_id"):
            if req not in row:
                raise ValueError(f"suite file {source}: row {i} has no {req!r}")
        kw = dict(row)
        if "seeds" in kw:
            kw["seeds"] = tuple(kw["seeds"])
        out.append(Scenario(**kw))
    return out


def load_suite(path: str | os.PathLike[str]) -> list[Scenario]:
    """Scenarios from a ``.json``, ``.yaml`` or ``.yml`` file (module docstring)."""
    p = os.fspath(path)
    if not os.path.isfile(p):
        raise FileNotFoundError(f"suite file {p!r} does not exist")
    with open(p, encoding="utf-8") as fh:
        text = fh.read()
    if p.endswith((".yaml", ".yml")):
        try:
            import yaml
        except ImportError as exc:
            raise ImportError(
                "YAML suites need PyYAML: pip install 'nh-envs[rl]' (or pip install pyyaml)"
            ) from exc
        rows = yaml.safe_load(text)
    elif p.endswith(".json"):
        rows = json.loads(text)
    else:
        raise ValueError(f"suite file {p!r} must end in .json, .yaml or .yml")
    return _from_rows(rows, p)


def get_suite(name_or_path: str | os.PathLike[str], check_envs: bool = False) -> list[Scenario]:
    """A suite by name (:data:`SUITES`) or from a file; validated (:func:`validate_suite`)."""
    key = os.fspath(name_or_path)
    if key in SUITES:
        rows = SUITES[key]()
    elif os.path.splitext(key)[1] in (".json", ".yaml", ".yml") or os.path.sep in key:
        rows = load_suite(key)
    else:
        raise ValueError(
            f"unknown suite {key!r}; choose one of {suite_names()} or give a .yaml/.json file"
        )
    validate_suite(rows, check_envs=check_envs)
    return rows


def validate_suite(rows: Sequence[Scenario], check_envs: bool = False) -> None:
    """Unique names and registered env ids (a clear error naming the row otherwise); with
    ``check_envs`` every scenario's env is built once, so a bad kwarg fails here, naming the
    scenario, before any episode runs."""
    import gymnasium as gym

    import nh_envs  # noqa: F401  (registers the ids)

    seen: set[str] = set()
    for sc in rows:
        if sc.name in seen:
            raise ValueError(f"suite has two scenarios named {sc.name!r}")
        seen.add(sc.name)
        if sc.env_id not in gym.registry:
            known = sorted(k for k in gym.registry if k.startswith("nh_envs/"))
            raise ValueError(
                f"scenario {sc.name!r}: unknown env id {sc.env_id!r}; "
                f"registered nh_envs ids: {known}"
            )
        if check_envs:
            try:
                gym.make(sc.env_id, disable_env_checker=True, **sc.env_kwargs).close()
            except (TypeError, ValueError, ImportError) as exc:
                raise type(exc)(f"scenario {sc.name!r} ({sc.env_id}): {exc}") from exc
