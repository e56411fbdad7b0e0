"""Sweep files: a base training config, the values to search and the seeds (``nh-envs sweep``).

A sweep file (``agents/configs/sweeps/``; :func:`load_sweep` takes a path or the name of one)::

    name: ppo_tracking_lr         # the sweep (default: the file's name)
    base: ppo_tracking            # a config of agents/configs/ by name, or a path (from this file)
    env: nh_envs/Tracking-v0      # the env id (default), as `nh-envs train --env`
    env_kwargs: {}                # over the base config's, as `--env-kwargs`
    overrides:                    # dotted keys of the base config, replaced before the search
      timesteps: 100000
      eval.freq: 20000
    search:                       # dotted keys; each a grid or a random distribution
      hyperparams.learning_rate: {grid: [1.0e-4, 3.0e-4]}
      hyperparams.ent_coef: {uniform: [0.0, 0.01]}   # also loguniform, randint (ends included),
                                                     # choice: [a, b, ...]
    samples: 2                    # random draws per grid point (default 1)
    sample_seed: 0                # the draws' seed: the same variants on every run
    seeds: [0, 1, 2]              # training seeds: every variant is trained on each
    metric: heldout/rmse_pos_ss   # <evaluation scenario>/<metric> of the periodic evaluation
    mode: min                     # or max
    asha: {grace_period: 20000, reduction_factor: 2}  # optional ASHA early stopping [env steps]
    cpus_per_trial: 1

The grid times the random draws gives the *variants* ``v0, v1, ...`` (:func:`expand`), drawn
here (numpy, ``sample_seed``) so that every seed of a variant trains the same values; a *trial*
is one (variant, seed), named ``v<i>_s<seed>``. :meth:`SweepConfig.trial_config` is a variant's
training config (the base with its values) and :meth:`SweepConfig.train_args` the
:class:`~agents.training.config.TrainArgs` of a trial. Every variant's config is checked as an
:class:`~agents.training.config.AgentConfig` when the file is read, before any training; errors name the
file and the key. Running a sweep is :mod:`agents.training.sweep`.
"""

from __future__ import annotations

import dataclasses
import itertools
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from nh_envs.readers import read_mapping
from nh_envs.validation import choice, integer, known_keys, positive, reals

from .config import CONFIG_DIR, AgentConfig, TrainArgs, jsonable
from .evaluation import SUMMARY_KEYS

__all__ = [
    "SweepConfig",
    "SWEEP_DIR",
    "expand",
    "load_sweep",
    "shipped_sweeps",
    "sweep_path",
    "trial_name",
]

SWEEP_DIR = CONFIG_DIR / "sweeps"
_KEYS = (
    "name",
    "base",
    "env",
    "env_kwargs",
    "overrides",
    "search",
    "samples",
    "sample_seed",
    "seeds",
    "metric",
    "mode",
    "asha",
    "cpus_per_trial",
)
_DISTRIBUTIONS = ("grid", "uniform", "loguniform", "randint", "choice")


@dataclass(frozen=True, slots=True)
class SweepConfig:
    """A resolved sweep file (module docstring)."""

    name: str  # the sweep's name (the default output folder runs/sweeps/<name>)
    source: str  # the sweep file
    base_file: str  # the base training config
    base: dict[str, Any]  # the base config's mapping, overrides applied
    env: str  # the env id of every trial
    env_kwargs: dict[str, Any]  # over the base config's env_kwargs
    search: dict[str, dict[str, Any]]  # dotted key -> {distribution: arguments}, as in the file
    variants: tuple[dict[str, Any], ...]  # dotted key -> value, one mapping per variant
    seeds: tuple[int, ...]  # training seeds of every variant
    metric: str  # "<scenario>/<metric>" of the evaluations
    mode: str  # "min" or "max"
    asha: dict[str, int] | None  # ASHA's grace_period and reduction_factor [env steps]; None: none
    cpus_per_trial: float  # Ray CPUs a trial holds

    def trial_config(self, variant: int) -> dict[str, Any]:
        """The training config (a YAML mapping) of variant ``variant``."""
        cfg = json.loads(json.dumps(self.base))  # a deep copy
        for key, value in self.variants[variant].items():
            _set(cfg, key, value)
        return cfg

    def timesteps(self, variant: int) -> int:
        """The env steps of training of variant ``variant``."""
        return AgentConfig.from_dict(self.trial_config(variant)).timesteps

    def train_args(self, variant: int, seed: int, config: Path, out: Path) -> TrainArgs:
        """The :class:`TrainArgs` of trial (variant, seed), as ``nh-envs train`` would build."""
        algo = str(self.base.get("algo", "ppo"))
        argv = ["--algo", algo, "--env", self.env, "--env-kwargs", json.dumps(self.env_kwargs)]
        argv += ["--config", str(config), "--seed", str(seed), "--out", str(out)]
        argv += ["--checkpoint-freq", "0", "--no-progress"]
        return TrainArgs(
            algo=algo,
            env=self.env,
            env_kwargs=dict(self.env_kwargs),
            config=str(config),
            seed=seed,
            out=str(out),
            checkpoint_freq=0,  # Tune restarts an unfinished trial from the start
            progress_bar=False,
            name=f"{self.name}_{trial_name(variant, seed)}",
            argv=tuple(argv),
        )

    def to_dict(self) -> dict[str, Any]:
        return jsonable(dataclasses.asdict(self))


def trial_name(variant: int, seed: int) -> str:
    return f"v{variant}_s{seed}"


def _set(cfg: dict[str, Any], key: str, value: Any) -> None:
    """``cfg[a][b][c] = value`` for the dotted key ``a.b.c`` (missing mappings are made)."""
    *path, last = key.split(".")
    node = cfg
    for part in path:
        if not isinstance(node.get(part), dict):
            node[part] = {}
        node = node[part]
    node[last] = value


def _draw(rng: np.random.Generator, where: str, kind: str, arg: Any) -> Any:
    if kind == "choice":
        if not isinstance(arg, list) or not arg:
            raise ValueError(f"{where}: choice needs a non-empty list, got {arg!r}")
        return arg[int(rng.integers(len(arg)))]
    if kind == "randint":
        lo, hi = (integer(f"{where}.randint[{i}]", v) for i, v in enumerate(arg))
        return int(rng.integers(lo, hi, endpoint=True))
    lo_f, hi_f = reals(f"{where}.{kind}", arg, 2, lo_open=kind == "loguniform", lo=0.0)
    if kind == "loguniform":
        return float(math.exp(rng.uniform(math.log(lo_f), math.log(hi_f))))
    return float(rng.uniform(lo_f, hi_f))


def expand(
    search: Mapping[str, Any], samples: int = 1, sample_seed: int = 0, where: str = "search"
) -> list[dict[str, Any]]:
    """The variants of a search space: every grid point, each with ``samples`` random draws
    of the other keys (one, with no random key)."""
    grid, rand = [], []
    for key, spec in search.items():
        spec = known_keys(f"{where}.{key}", spec, _DISTRIBUTIONS)
        if len(spec) != 1:
            raise ValueError(
                f"{where}.{key} must give one of {list(_DISTRIBUTIONS)}, got {sorted(spec)}"
            )
        ((kind, arg),) = spec.items()
        if kind == "grid":
            if not isinstance(arg, list) or not arg:
                raise ValueError(f"{where}.{key}: grid needs a non-empty list, got {arg!r}")
            grid.append((key, arg))
        else:
            rand.append((key, kind, arg))
    rng = np.random.default_rng(sample_seed)
    out = []
    for point in itertools.product(*(values for _, values in grid)):
        for _ in range(samples if rand else 1):
            v = {key: val for (key, _), val in zip(grid, point)}
            v.update({key: _draw(rng, f"{where}.{key}", kind, arg) for key, kind, arg in rand})
            out.append(v)
    return out


def _base_file(base: Any, here: Path) -> Path:
    if not isinstance(base, str) or not base:
        raise ValueError("a sweep needs 'base': a config name of agents/configs/ or a path")
    p = Path(base)
    if p.suffix not in (".yaml", ".yml") and len(p.parts) == 1:
        p = CONFIG_DIR / f"{base}.yaml"
    elif not p.is_absolute():
        p = here / p
    if not p.is_file():
        raise FileNotFoundError(f"base config {base!r}: no such file {p}")
    return p


def sweep_path(name_or_path: str | Path) -> Path:
    """A sweep file: a path, or the name of one of ``agents/configs/sweeps/``."""
    p = Path(name_or_path)
    if not p.is_file() and p.suffix == "" and len(p.parts) == 1:
        p = SWEEP_DIR / f"{name_or_path}.yaml"
    if not p.is_file():
        raise FileNotFoundError(
            f"sweep {name_or_path}: no such file (shipped sweeps: {shipped_sweeps()})"
        )
    return p


def load_sweep(name_or_path: str | Path) -> SweepConfig:
    """Read and check a sweep file; every variant's config is checked as an
    :class:`AgentConfig` here, before any training."""
    p = sweep_path(name_or_path)
    where = f"sweep {p}"
    d = known_keys(where, read_mapping(p, "sweep"), _KEYS)
    base_file = _base_file(d.get("base"), p.parent)
    base = read_mapping(base_file, "base config")
    overrides = d.get("overrides") or {}
    if not isinstance(overrides, Mapping):
        raise ValueError(f"{where}.overrides must map config keys to values, got {overrides!r}")
    for key, value in overrides.items():
        _set(base, str(key), value)
    search = d.get("search")
    if not isinstance(search, Mapping) or not search:
        raise ValueError(f"{where}: 'search' must map config keys to a grid or a distribution")
    samples = integer(f"{where}.samples", d.get("samples", 1), lo=1)
    variants = expand(search, samples, integer(f"{where}.sample_seed", d.get("sample_seed", 0)))
    seeds = tuple(
        integer(f"{where}.seeds[{i}]", s, lo=0) for i, s in enumerate(d.get("seeds", [0]))
    )
    if not seeds or len(set(seeds)) != len(seeds):
        raise ValueError(f"{where}.seeds must be distinct integers, got {list(seeds)}")
    env_kwargs = d.get("env_kwargs") or {}
    if not isinstance(env_kwargs, dict):
        raise ValueError(f"{where}.env_kwargs must be a mapping, got {env_kwargs!r}")
    asha = d.get("asha")
    if asha is not None:
        asha = known_keys(f"{where}.asha", asha, ["grace_period", "reduction_factor"])
        asha = {k: integer(f"{where}.asha.{k}", v, lo=1) for k, v in asha.items()}
    sweep = SweepConfig(
        name=str(d.get("name") or p.stem),
        source=str(p.resolve()),
        base_file=str(base_file),
        base=base,
        env=str(d.get("env", "nh_envs/Tracking-v0")),
        env_kwargs=dict(env_kwargs),
        search={str(k): dict(v) for k, v in search.items()},
        variants=tuple(variants),
        seeds=seeds,
        metric=str(d.get("metric", "heldout/rmse_pos_ss")),
        mode=choice(f"{where}.mode", d.get("mode", "min"), ("min", "max")),
        asha=asha,
        cpus_per_trial=positive(f"{where}.cpus_per_trial", d.get("cpus_per_trial", 1)),
    )
    cfgs = [
        AgentConfig.from_dict(sweep.trial_config(i), where=f"{where}, variant v{i}")
        for i in range(len(variants))
    ]
    scenario, _, metric = sweep.metric.partition("/")
    if scenario not in cfgs[0].eval.scenarios or metric not in SUMMARY_KEYS:
        raise ValueError(
            f"{where}.metric must be <scenario>/<metric> with a scenario of the config's eval "
            f"({sorted(cfgs[0].eval.scenarios)}) and a metric of {list(SUMMARY_KEYS)}, "
            f"got {sweep.metric!r}"
        )
    if cfgs[0].eval.freq == 0 and asha is not None:
        raise ValueError(f"{where}: asha needs periodic evaluations (eval.freq > 0)")
    return sweep


def shipped_sweeps() -> Sequence[str]:
    """The names of the sweep files of ``agents/configs/sweeps/``."""
    return sorted(p.stem for p in SWEEP_DIR.glob("*.yaml"))
