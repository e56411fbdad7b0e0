"""Scenario suites: data, one row per scenario (docs/benchmarks.md, "The scenario suite").

A :class:`Scenario` is an env id, its kwargs (plant, robot, reference, ε, grip, friction,
disturbance, the mismatch between the controllers' nominal model and the plant, noise,
duration) and the seeds it is evaluated on. A named suite is a data file of
``nh_envs/bench/suite_data/`` (:data:`SUITE_DIR`): ``<name>.json`` (or ``.yaml``/``.yml``) is
the suite ``<name>``, so adding a file adds a suite. Shipped:

* ``default`` (``default.json``): every paper experiment of docs/controllers.md (their preset
  ids), the rigid references (circle, lemniscate, figure-eight, held-out random splines), the
  flexible plant at ε ∈ {1e-4, 1e-3, 1e-2} with and without low grip, +50 % payload, wheel
  radius and half-track off by 10 %, bounded disturbance torques, friction, measurement noise,
  the ``actuation`` group (actuator delay, a halved true torque limit, × 2 payload, grip 0.3 at
  ε = 1e-2, ten times the pose noise: what the papers' laws do not model), path following,
  parking and the pymunk plant (group ``pymunk``: the rigid rows ``circle``, ``lemniscate``,
  ``spline_9001``, ``path_lemniscate`` and ``parking`` with ``plant: pymunk``, paired with them
  for the sim-to-sim gap, and ``parking_obstacles``). ``make bench`` runs it.
* ``smoke`` (``smoke.json``): a short subset for CI (seconds per policy).

**Seeds.** Evaluation seeds are >= :data:`nh_envs.evaluation.EVAL_SEED_BASE` (1000);
random-spline references use shapes seeded >= 9000. Seeds below 1000 are for tuning and
training: never the seeds evaluated.

Values the papers leave out (speeds, grip µ_f, disturbance levels) are chosen once in the data
files and never tuned per policy. A suite file (:func:`load_suite`, read by
:func:`nh_envs.readers.read_data`) is a list of rows with the fields of :class:`Scenario`
(``name``, ``env_id``, ``env_kwargs``, ``seeds``, ``group``, ``description``), or a mapping
with a ``scenarios`` list (and an optional ``description`` of the suite). The shipped suites
are JSON, so the base install reads them without PyYAML.
"""

from __future__ import annotations

import functools
import os
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..evaluation import EVAL_SEED_BASE
from ..readers import DATA_SUFFIXES, read_data
from ..validation import file_name

__all__ = [
    "Scenario",
    "SUITES",
    "EVAL_SEED_BASE",
    "PYMUNK_SCENARIOS",
    "SUITE_DIR",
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
    return _from_rows(read_data(p, "suite file"), p)


#: the directory of the named suites: ``<name>.json`` (``.yaml``, ``.yml``) is the suite ``<name>``
SUITE_DIR = Path(__file__).resolve().parent / "suite_data"


def _named_suites(directory: Path = SUITE_DIR) -> dict[str, Callable[[], list[Scenario]]]:
    """``{name: reader}`` of the suite files of ``directory`` (two files of one name: an error)."""
    files: dict[str, Path] = {}
    for p in sorted(directory.iterdir()):
        if p.suffix in DATA_SUFFIXES and p.is_file():
            if p.stem in files:
                raise RuntimeError(f"two files define the suite {p.stem!r}: {files[p.stem]}, {p}")
            files[p.stem] = p
    return {name: functools.partial(load_suite, p) for name, p in files.items()}


#: suite name -> a function returning its rows (read from its file of :data:`SUITE_DIR`)
SUITES: dict[str, Callable[[], list[Scenario]]] = _named_suites()
# the splits (docs/benchmarks.md, "The protocol"): dev (the default suite) is for every choice,
# test (suite_data/test.json: new instances, benchmarks/make_test_split.py, drawn once) for the
# headline only
SUITES["dev"] = SUITES["default"]


#: the default suite's pymunk rows (group ``pymunk``)
PYMUNK_SCENARIOS: list[Scenario] = [sc for sc in SUITES["default"]() if sc.group == "pymunk"]


def suite_names() -> list[str]:
    return sorted(SUITES)


def get_suite(name_or_path: str | os.PathLike[str], check_envs: bool = False) -> list[Scenario]:
    """A suite by name (:data:`SUITES`) or from a file; validated (:func:`validate_suite`)."""
    key = os.fspath(name_or_path)
    if key in SUITES:
        rows = SUITES[key]()
    elif os.path.splitext(key)[1] in DATA_SUFFIXES or os.path.sep in key:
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
