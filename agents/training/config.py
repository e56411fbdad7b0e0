"""The typed arguments of a training run: YAML configs, command-line arguments, their merge.

Configs (``agents/configs/<algo>_<task>.yaml``, the default for ``--algo`` on the env's task)
hold the keys of :class:`AgentConfig`; :func:`load_config` reads one and :func:`resolve_run`
lays the command line (:class:`TrainArgs`) over it; :func:`check_out_dir` checks ``--out``
before a run (:func:`train_outputs`: what the run writes there). Every dataclass is frozen and
checks its fields with :mod:`nh_envs.validation` (a message names ``Class.field``); unknown
YAML keys raise ``TypeError`` naming the file and the valid keys. A file is read by
:func:`nh_envs.readers.read_mapping` (pyyaml is imported then).

Seeds: training env ``i`` is seeded ``seed + i``; evaluation episodes use ``eval.seed + k``
(default :data:`EVAL_SEED` + k), never a training seed.

``vec_env`` picks what the training envs run in (:func:`agents.training.envs.make_training_venv`):
``native`` (:class:`agents.wrappers.vec_env.NativeVecEnv`, nh-envs' batched vector env) or ``dummy``
(SB3's ``DummyVecEnv`` of single envs); left out, :func:`resolve_run` sets
:func:`default_vec_env` (native for the rigid and flexible plants from
:data:`NATIVE_MIN_ENVS` envs on, where it is faster: see ``benchmarks/bench_training.py``;
dummy below that, for the pymunk plant and for residual agents).
"""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from nh_envs.readers import read_mapping
from nh_envs.validation import (
    InvalidTypeError,
    boolean,
    choice,
    integer,
    known_keys,
    output_dir,
    positive,
    real,
)

from ..wrappers.residual import MAX_SCALE
from .algorithms import check_algo

__all__ = [
    "NormalizeConfig",
    "EvalConfig",
    "ResidualConfig",
    "AgentConfig",
    "TrainArgs",
    "EVAL_SEED",
    "CONFIG_DIR",
    "task_of",
    "default_config_path",
    "load_config",
    "resolve_run",
    "train_outputs",
    "check_out_dir",
    "jsonable",
    "VEC_ENVS",
    "default_vec_env",
]

CONFIG_DIR = Path(__file__).resolve().parents[1] / "configs"
EVAL_SEED = 1_000_000  # evaluation episodes are seeded from here: never a training seed
#: the lowest evaluation seed: training envs are seeded ``seed + i`` from the command line's
#: ``--seed`` (small numbers), so evaluation seeds stay apart from them
MIN_EVAL_SEED = 10_000
#: what the training envs run in: nh-envs' native vector env or SB3's DummyVecEnv
VEC_ENVS = ("native", "dummy")


@dataclass(frozen=True, slots=True)
class NormalizeConfig:
    """``VecNormalize`` settings (``enabled: false`` trains on raw observations)."""

    enabled: bool = True  # wrap the training envs in VecNormalize
    norm_obs: bool = True  # normalise observations by their running mean and variance
    norm_reward: bool = True  # scale rewards by the running std of the discounted return
    clip_obs: float = 10.0  # bound of the normalised observation [std]
    clip_reward: float = 10.0  # bound of the scaled reward [std]

    def __post_init__(self) -> None:
        for f in ("enabled", "norm_obs", "norm_reward"):
            boolean(f"NormalizeConfig.{f}", getattr(self, f))
        positive("NormalizeConfig.clip_obs", self.clip_obs)
        positive("NormalizeConfig.clip_reward", self.clip_reward)


@dataclass(frozen=True, slots=True)
class EvalConfig:
    """The periodic evaluation through :func:`nh_envs.evaluation.evaluate`.

    ``scenarios`` maps a name to env-kwarg overrides on top of the training kwargs (``{}``:
    the training distribution, on held-out seeds). ``baselines`` are evaluated once at the end
    on the same episodes, for the card's comparison.
    """

    freq: int = 50_000  # env steps between evaluations (0: only the final one)
    episodes: int = 6  # episodes per scenario
    seed: int = EVAL_SEED  # episode k of a scenario is seeded seed + k (>= MIN_EVAL_SEED)
    scenarios: dict[str, dict[str, Any]] = field(default_factory=lambda: {"heldout": {}})
    baselines: tuple[str, ...] = ()  # baseline names (baselines.BASELINES) for comparison

    def __post_init__(self) -> None:
        integer("EvalConfig.freq", self.freq, lo=0)
        integer("EvalConfig.episodes", self.episodes, lo=1)
        integer("EvalConfig.seed", self.seed, lo=MIN_EVAL_SEED)
        if not self.scenarios:
            raise ValueError("EvalConfig.scenarios must name at least one scenario")
        if isinstance(self.baselines, str):
            raise InvalidTypeError(
                f"EvalConfig.baselines must be a list of baseline names, got {self.baselines!r}"
            )
        object.__setattr__(self, "baselines", tuple(self.baselines))


@dataclass(frozen=True, slots=True)
class ResidualConfig:
    """A residual agent: ``ResidualWrapper(env, baseline, scale, gains)`` around every env."""

    baseline: str = "backstepping"  # the baseline the agent corrects (baselines.BASELINES)
    scale: float = 0.1  # bound of the correction [fraction of the torque limit τ_max]
    gains: dict[str, Any] = field(default_factory=dict)  # the baseline's gain overrides

    def __post_init__(self) -> None:
        real("ResidualConfig.scale", self.scale, lo=0.0, hi=MAX_SCALE)


@dataclass(frozen=True, slots=True)
class AgentConfig:
    """One (algorithm, task) configuration: the YAML file's keys."""

    algo: str = "ppo"  # one of agents.training.algorithms.ALGOS
    timesteps: int = 500_000  # env steps of training (all envs together)
    n_envs: int = 8  # in-process training envs
    vec_env: str | None = None  # "native" | "dummy" (VEC_ENVS); None: default_vec_env
    env_kwargs: dict[str, Any] = field(default_factory=dict)  # gym.make kwargs of the envs
    hyperparams: dict[str, Any] = field(default_factory=dict)  # the SB3 algorithm's kwargs
    normalize: NormalizeConfig = field(default_factory=NormalizeConfig)
    eval: EvalConfig = field(default_factory=EvalConfig)
    residual: ResidualConfig | None = None  # None: a plain agent
    checkpoint_freq: int = 100_000  # env steps between checkpoints (0: none)
    #: potential-based shaping added to the env's reward in training only (Ng, Harada & Russell
    #: 1999: F = γ Φ(s') − Φ(s) leaves the optimal policy unchanged), Φ = −distance · ρ with ρ
    #: the env's ``position_error`` [m] (``distance`` [1/m]); ``None``: the env's reward as is
    #: and, also in training only, the terms of :class:`agents.training.envs.RewardTerms` (keys
    #: :data:`agents.training.envs.SHAPING_KEYS`: ``kernel``, ``kernel_sigma`` [m], ``correction``)
    reward_shaping: dict[str, float] | None = None
    #: a pure agent observes :data:`agents.wrappers.features.FEATURE_NAMES` too (a residual agent always)
    features: bool = False
    notes: str = ""  # free text, recorded in the card

    def __post_init__(self) -> None:
        check_algo("AgentConfig.algo", self.algo)
        integer("AgentConfig.timesteps", self.timesteps, lo=1)
        integer("AgentConfig.n_envs", self.n_envs, lo=1)
        if self.vec_env is not None:
            choice("AgentConfig.vec_env", self.vec_env, VEC_ENVS)
            if self.vec_env == "native" and self.residual is not None:
                raise ValueError(
                    "AgentConfig.vec_env 'native' cannot run a residual agent (the residual "
                    "wrapper runs a baseline per env): use vec_env: dummy"
                )
        integer("AgentConfig.checkpoint_freq", self.checkpoint_freq, lo=0)
        boolean("AgentConfig.features", self.features)
        if self.reward_shaping is not None:
            shaping = known_keys("AgentConfig.reward_shaping", self.reward_shaping, _SHAPING)
            for k in _SHAPING:
                real(f"AgentConfig.reward_shaping.{k}", shaping.get(k, 0.0))

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], where: str = "config") -> AgentConfig:
        """The config of a YAML mapping (``where`` names it in errors, e.g. the file)."""
        d = known_keys(where, data, _names(cls))
        if "normalize" in d:
            nz = known_keys(f"{where}.normalize", d["normalize"] or {}, _names(NormalizeConfig))
            d["normalize"] = NormalizeConfig(**nz)
        if "eval" in d:
            ev = known_keys(f"{where}.eval", d["eval"] or {}, _names(EvalConfig))
            d["eval"] = EvalConfig(**ev)
        if d.get("reward_shaping") is not None:
            rs = known_keys(f"{where}.reward_shaping", d["reward_shaping"], _SHAPING)
            d["reward_shaping"] = {k: real(f"{where}.reward_shaping.{k}", v) for k, v in rs.items()}
        if d.get("residual") is not None:
            res = known_keys(f"{where}.residual", d["residual"], _names(ResidualConfig))
            d["residual"] = ResidualConfig(**res)
        return cls(**d)

    def to_dict(self) -> dict[str, Any]:
        """The config as JSON (the card's ``config``)."""
        return jsonable(dataclasses.asdict(self))


#: the keys of ``reward_shaping`` (agents.training.envs.SHAPING_KEYS; not imported: envs imports config)
_SHAPING = ("distance", "kernel", "kernel_sigma", "correction")


def _names(cls: type) -> list[str]:
    return [f.name for f in dataclasses.fields(cls)]


@dataclass(frozen=True, slots=True)
class TrainArgs:
    """The arguments of one training run (``nh-envs train``'s options; ``None``: the config's)."""

    algo: str  # one of agents.training.algorithms.ALGOS
    env: str = "nh_envs/Tracking-v0"  # a registered nh_envs id
    env_kwargs: dict[str, Any] = field(default_factory=dict)  # over the config's env_kwargs
    config: str | None = None  # YAML path; None: agents/configs/<algo>_<task>.yaml if present
    timesteps: int | None = None  # env steps of training
    seed: int = 0  # training env i is seeded seed + i; SB3 and torch are seeded seed
    out: str = "runs/agent"  # output directory
    n_envs: int | None = None  # in-process training envs
    eval_freq: int | None = None  # env steps between evaluations (0: only the final one)
    eval_episodes: int | None = None  # episodes per evaluation scenario
    residual: str | None = None  # baseline name: train a residual agent
    residual_scale: float | None = None  # the correction's bound [fraction of τ_max]
    checkpoint_freq: int | None = None  # env steps between checkpoints (0: none)
    checkpoint_dir: str | None = None  # default: <out>/checkpoints
    tensorboard: bool | str = False  # log to TensorBoard: True: <out>/tb; a str: that directory
    progress_bar: bool = True  # SB3's progress bar
    name: str | None = None  # the agent's name (default: the out directory's name)
    argv: tuple[str, ...] | None = None  # the command line, for the card (None: sys.argv)

    def __post_init__(self) -> None:
        check_algo("TrainArgs.algo", self.algo)
        if not isinstance(self.env_kwargs, Mapping):
            raise InvalidTypeError(
                f"TrainArgs.env_kwargs (--env-kwargs) must be a dict (a JSON object), "
                f"got {self.env_kwargs!r}"
            )
        integer("TrainArgs.seed", self.seed, lo=0)
        for f, lo in (("timesteps", 1), ("n_envs", 1), ("eval_episodes", 1)):
            if getattr(self, f) is not None:
                integer(f"TrainArgs.{f}", getattr(self, f), lo=lo)
        for f in ("eval_freq", "checkpoint_freq"):
            if getattr(self, f) is not None:
                integer(f"TrainArgs.{f}", getattr(self, f), lo=0)
        if self.residual_scale is not None:
            real("TrainArgs.residual_scale", self.residual_scale, lo=0.0, hi=MAX_SCALE)
        if not (isinstance(self.tensorboard, str) and self.tensorboard):
            boolean("TrainArgs.tensorboard (a bool or a directory)", self.tensorboard)
        boolean("TrainArgs.progress_bar", self.progress_bar)


def task_of(env_id: str) -> str:
    """The task of a registered id (``nh_envs/Tracking-v0`` -> ``tracking``)."""
    import nh_envs

    kw = nh_envs.ENV_IDS.get(env_id)
    if kw is None:
        raise ValueError(f"unknown env id {env_id!r}; registered: {sorted(nh_envs.ENV_IDS)}")
    return str(kw.get("task", "tracking"))


def default_config_path(algo: str, task: str) -> Path:
    """The shipped config of (algo, task): ``agents/configs/<algo>_<task>.yaml``."""
    return CONFIG_DIR / f"{algo}_{task}.yaml"


def load_config(path: str | os.PathLike[str] | None, algo: str, task: str) -> AgentConfig:
    """The config at ``path`` (or the shipped default for (algo, task), or the defaults)."""
    p = Path(path) if path is not None else default_config_path(algo, task)
    if path is None and not p.is_file():
        return AgentConfig(algo=algo)
    if not p.is_file():
        raise FileNotFoundError(f"config {p}: no such file (shipped configs: {CONFIG_DIR})")
    data = read_mapping(p, "config")
    cfg = AgentConfig.from_dict(data, where=f"config {p}")
    if cfg.algo != algo:
        raise ValueError(f"config {p} is for algo {cfg.algo!r}, but --algo is {algo!r}")
    return cfg


def resolve_run(args: TrainArgs) -> tuple[AgentConfig, dict[str, Any], str]:
    """The effective config (file + command line), env kwargs and task of a run."""
    task = task_of(args.env)
    cfg = load_config(args.config, args.algo, task)
    over: dict[str, Any] = {}
    if args.timesteps is not None:
        over["timesteps"] = int(args.timesteps)
    if args.n_envs is not None:
        over["n_envs"] = int(args.n_envs)
    if args.checkpoint_freq is not None:
        over["checkpoint_freq"] = int(args.checkpoint_freq)
    ev = cfg.eval
    if args.eval_freq is not None:
        ev = dataclasses.replace(ev, freq=int(args.eval_freq))
    if args.eval_episodes is not None:
        ev = dataclasses.replace(ev, episodes=int(args.eval_episodes))
    over["eval"] = ev
    if args.residual is not None:
        res = cfg.residual or ResidualConfig()
        res = dataclasses.replace(res, baseline=args.residual)
        over["residual"] = res
    if args.residual_scale is not None:
        cur: ResidualConfig | None = over.get("residual", cfg.residual)
        if cur is None:
            raise ValueError("--residual-scale needs --residual BASELINE (or a residual config)")
        over["residual"] = dataclasses.replace(cur, scale=float(args.residual_scale))
    env_kwargs = {**cfg.env_kwargs, **args.env_kwargs}  # the command line's over the config's
    if cfg.vec_env is None:
        per_env = over.get("residual", cfg.residual) is not None or bool(cfg.features)
        per_env = per_env or bool(set(cfg.reward_shaping or {}) - {"distance"})
        n_envs = int(over.get("n_envs", cfg.n_envs))
        over["vec_env"] = default_vec_env(args.env, env_kwargs, per_env, n_envs)
    cfg = dataclasses.replace(cfg, **over)
    return cfg, env_kwargs, task


def train_outputs(args: TrainArgs, cfg: AgentConfig) -> list[str]:
    """What a run of ``args`` and ``cfg`` writes into ``args.out`` (agents.training's module
    docstring); a trailing ``/`` marks a directory."""
    from ..files.safe_format import STATS_FILE, WEIGHTS_FILE

    files = [WEIGHTS_FILE, "card.json", "learning_curve.png"]
    if cfg.normalize.enabled and cfg.normalize.norm_obs:
        files.append(STATS_FILE)
    if cfg.checkpoint_freq > 0 and args.checkpoint_dir is None:
        files.append("checkpoints/")
    if args.tensorboard is True:  # a bare --tensorboard logs to <out>/tb
        files.append("tb/")
    return files


def check_out_dir(out: str, outputs: list[str], overwrite: bool = False) -> None:
    """``--out`` before any work (:func:`nh_envs.validation.output_dir`: a ``ValueError`` if it
    is a file, cannot be created or written, or is a non-empty directory without
    ``overwrite``). With ``overwrite`` a run replaces its own files and keeps the others."""
    output_dir(out, outputs, overwrite=overwrite, writer="a training run")


#: from this many envs on, the native vector env trains faster than DummyVecEnv (PPO steps per
#: CPU second, ``benchmarks/bench_training.py``; the measurement: docs/training-notes.md)
NATIVE_MIN_ENVS = 16


def default_vec_env(
    env_id: str, env_kwargs: Mapping[str, Any], residual: bool, n_envs: int = NATIVE_MIN_ENVS
) -> str:
    """``"native"`` for the rigid and flexible plants with at least :data:`NATIVE_MIN_ENVS`
    envs (where it is the faster, ``benchmarks/bench_training.py``), ``"dummy"`` below that,
    for the pymunk plant (stepped one robot at a time either way) and for residual agents (the
    residual wrapper runs a baseline per env)."""
    import nh_envs

    plants = {str(env_kwargs.get("plant", nh_envs.ENV_IDS[env_id].get("plant", "rigid")))}
    randomize = env_kwargs.get("randomize") or {}
    if isinstance(randomize, Mapping) and randomize.get("plant") is not None:
        drawn = randomize["plant"]
        plants |= {drawn} if isinstance(drawn, str) else {str(p) for p in drawn}
    if residual or not plants <= {"rigid", "flexible"} or n_envs < NATIVE_MIN_ENVS:
        return "dummy"
    return "native"


def jsonable(x: Any) -> Any:
    """``x`` as JSON values (numpy scalars as numbers, non-finite floats as null, tuples as
    lists, anything else as its repr)."""
    if isinstance(x, Mapping):
        return {str(k): jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [jsonable(v) for v in x]
    if isinstance(x, (np.floating, np.integer)):
        return x.item()
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, (str, int, float, bool)) or x is None:
        return x
    return repr(x)
