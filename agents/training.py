"""Training SB3 agents on nh-envs: typed arguments, YAML configs, evaluation, cards.

``train(TrainArgs(...))`` (and ``nh-envs train``, :mod:`agents.cli`) runs one of
stable-baselines3's PPO, SAC or TD3 **as it is** on ``n_envs`` in-process envs
(``DummyVecEnv`` of ``gym.make(env_id, **env_kwargs)``, each in a ``Monitor``), with
``VecNormalize`` when the config asks for it, SB3's progress bar, a periodic evaluation through
:func:`nh_envs.evaluation.evaluate` on held-out seeds, checkpoints, optional TensorBoard, and
writes to ``--out``::

    model.zip  vecnormalize.pkl  card.json  learning_curve.png  [checkpoints/]  [tb/]

The card records the command line, the seed, the timesteps, the wall time, the package
versions, the full config (hyperparameters, env kwargs, the randomization ranges) and the final
evaluation metrics. The same seed and config give the same model (tested on a short run).

Configs (``agents/configs/<algo>_<task>.yaml``, the default for ``--algo`` on the env's task)
hold the keys of :class:`AgentConfig`; command-line values override them. Seeds: training env
``i`` is seeded ``seed + i``; evaluation episodes use ``eval.seed + k`` (default 1 000 000 + k),
never a training seed.
"""

from __future__ import annotations

import copy
import dataclasses
import json
import math
import os
import platform
import shlex
import sys
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .load import CARD_FORMAT, AgentPolicy, clone_policy

__all__ = [
    "TrainArgs",
    "AgentConfig",
    "NormalizeConfig",
    "EvalConfig",
    "ResidualConfig",
    "load_config",
    "default_config_path",
    "train",
    "CONFIG_DIR",
    "ALGOS",
]

ALGOS = ("ppo", "sac", "td3")
CONFIG_DIR = Path(__file__).resolve().parent / "configs"
_TASK_OF_ID = {"Tracking": "tracking", "PathFollowing": "path_following", "Parking": "parking"}
EVAL_SEED = 1_000_000  # evaluation episodes are seeded from here: never a training seed


def _check_keys(where: str, given: Mapping[str, Any], cls: type) -> None:
    valid = [f.name for f in dataclasses.fields(cls)]
    unknown = sorted(set(given) - set(valid))
    if unknown:
        raise TypeError(f"{where} got unknown key(s) {unknown}; valid: {valid}")


@dataclass(frozen=True)
class NormalizeConfig:
    """``VecNormalize`` settings (``enabled: false`` trains on raw observations)."""

    enabled: bool = True
    norm_obs: bool = True
    norm_reward: bool = True
    clip_obs: float = 10.0
    clip_reward: float = 10.0


@dataclass(frozen=True)
class EvalConfig:
    """The periodic evaluation through :func:`nh_envs.evaluation.evaluate`.

    ``scenarios`` maps a name to env-kwarg overrides on top of the training kwargs (``{}``:
    the training distribution, on held-out seeds). ``baselines`` are evaluated once at the end
    on the same episodes, for the card's comparison.
    """

    freq: int = 50_000  # env steps between evaluations (0: only the final one)
    episodes: int = 6
    seed: int = EVAL_SEED
    scenarios: dict[str, dict[str, Any]] = field(default_factory=lambda: {"heldout": {}})
    baselines: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if self.freq < 0 or self.episodes < 1:
            raise ValueError(f"eval.freq must be >= 0 and eval.episodes >= 1, got {self}")
        if self.seed < 10_000:
            raise ValueError(
                f"eval.seed must be >= 10000 (training envs are seeded from --seed), got {self.seed}"
            )
        if not self.scenarios:
            raise ValueError("eval.scenarios must name at least one scenario")
        object.__setattr__(self, "baselines", tuple(self.baselines))


@dataclass(frozen=True)
class ResidualConfig:
    """A residual agent: ``ResidualWrapper(env, baseline, scale)`` around every env."""

    baseline: str = "backstepping"
    scale: float = 0.3
    gains: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class AgentConfig:
    """One (algorithm, task) configuration: the YAML file's keys."""

    algo: str = "ppo"
    timesteps: int = 500_000
    n_envs: int = 8
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    hyperparams: dict[str, Any] = field(default_factory=dict)
    normalize: NormalizeConfig = field(default_factory=NormalizeConfig)
    eval: EvalConfig = field(default_factory=EvalConfig)
    residual: ResidualConfig | None = None
    checkpoint_freq: int = 100_000  # env steps between checkpoints (0: none)
    #: potential-based shaping added to the env's reward in training only (Ng, Harada & Russell
    #: 1999: F = γ Φ(s') − Φ(s) leaves the optimal policy unchanged), Φ = −distance · ρ with ρ
    #: the env's ``position_error`` [m]; ``None``: the env's reward as is
    reward_shaping: dict[str, float] | None = None
    notes: str = ""

    def __post_init__(self) -> None:
        if self.algo not in ALGOS:
            raise ValueError(f"algo must be one of {ALGOS}, got {self.algo!r}")
        if self.timesteps < 1 or self.n_envs < 1 or self.checkpoint_freq < 0:
            raise ValueError(
                f"timesteps and n_envs must be >= 1, checkpoint_freq >= 0; got "
                f"{self.timesteps}, {self.n_envs}, {self.checkpoint_freq}"
            )

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], where: str = "config") -> AgentConfig:
        _check_keys(where, data, cls)
        d = dict(data)
        if "normalize" in d:
            _check_keys(f"{where}.normalize", d["normalize"] or {}, NormalizeConfig)
            d["normalize"] = NormalizeConfig(**(d["normalize"] or {}))
        if "eval" in d:
            _check_keys(f"{where}.eval", d["eval"] or {}, EvalConfig)
            d["eval"] = EvalConfig(**(d["eval"] or {}))
        if d.get("reward_shaping") is not None:
            rs = dict(d["reward_shaping"])
            bad = sorted(set(rs) - {"distance"})
            if bad:
                raise TypeError(f"{where}.reward_shaping got unknown key(s) {bad}; valid: distance")
            d["reward_shaping"] = {"distance": float(rs.get("distance", 0.0))}
        if d.get("residual") is not None:
            _check_keys(f"{where}.residual", d["residual"], ResidualConfig)
            d["residual"] = ResidualConfig(**d["residual"])
        return cls(**d)

    def to_dict(self) -> dict[str, Any]:
        return _jsonable(dataclasses.asdict(self))


@dataclass(frozen=True)
class TrainArgs:
    """The arguments of one training run (``nh-envs train``'s options)."""

    algo: str
    env: str = "nh_envs/Tracking-v0"
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    config: str | None = None  # YAML path; None: agents/configs/<algo>_<task>.yaml if present
    timesteps: int | None = None  # overrides the config
    seed: int = 0
    out: str = "runs/agent"
    n_envs: int | None = None
    eval_freq: int | None = None
    eval_episodes: int | None = None
    residual: str | None = None  # baseline name: train a residual agent
    residual_scale: float | None = None
    checkpoint_freq: int | None = None
    checkpoint_dir: str | None = None  # default: <out>/checkpoints
    tensorboard: bool = False
    progress_bar: bool = True
    name: str | None = None  # the agent's name (default: the out directory's name)
    argv: tuple[str, ...] | None = None  # the command line, for the card

    def __post_init__(self) -> None:
        if self.algo not in ALGOS:
            raise ValueError(f"--algo must be one of {ALGOS}, got {self.algo!r}")
        if not isinstance(self.env_kwargs, Mapping):
            raise TypeError(f"--env-kwargs must be a JSON object, got {self.env_kwargs!r}")


def task_of(env_id: str) -> str:
    """The task of a registered id (``nh_envs/Tracking-v0`` -> ``tracking``)."""
    import nh_envs

    kw = nh_envs.ENV_IDS.get(env_id)
    if kw is None:
        raise ValueError(f"unknown env id {env_id!r}; registered: {sorted(nh_envs.ENV_IDS)}")
    return str(kw.get("task", "tracking"))


def default_config_path(algo: str, task: str) -> Path:
    return CONFIG_DIR / f"{algo}_{task}.yaml"


def load_config(path: str | os.PathLike[str] | None, algo: str, task: str) -> AgentConfig:
    """The config at ``path`` (or the shipped default for (algo, task), or the defaults)."""
    import yaml

    p = Path(path) if path is not None else default_config_path(algo, task)
    if path is None and not p.is_file():
        return AgentConfig(algo=algo)
    if not p.is_file():
        raise FileNotFoundError(f"config {p}: no such file (shipped configs: {CONFIG_DIR})")
    try:
        data = yaml.safe_load(p.read_text()) or {}
    except yaml.YAMLError as exc:
        raise ValueError(f"config {p}: invalid YAML ({exc})") from None
    if not isinstance(data, Mapping):
        raise ValueError(f"config {p}: expected a mapping of keys, got {type(data).__name__}")
    cfg = AgentConfig.from_dict(data, where=f"config {p}")
    if cfg.algo != algo:
        raise ValueError(f"config {p} is for algo {cfg.algo!r}, but --algo is {algo!r}")
    return cfg


def _merge(base: Mapping[str, Any], over: Mapping[str, Any]) -> dict[str, Any]:
    out = dict(base)
    for k, v in over.items():
        out[k] = v
    return out


def _jsonable(x: Any) -> Any:
    if isinstance(x, Mapping):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, (np.floating, np.integer)):
        return x.item()
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, (str, int, float, bool)) or x is None:
        return x
    return repr(x)


# -- env construction -------------------------------------------------------------------------
def make_env_fn(
    env_id: str,
    env_kwargs: Mapping[str, Any],
    residual: ResidualConfig | None,
    shaping: Mapping[str, float] | None = None,
    gamma: float = 0.99,
) -> Any:
    """A thunk for one training env (a ``Monitor``-wrapped ``gym.make``, residual if asked)."""

    def thunk() -> Any:
        import gymnasium as gym
        from stable_baselines3.common.monitor import Monitor

        import nh_envs  # noqa: F401

        env = gym.make(env_id, disable_env_checker=True, **dict(env_kwargs))
        if residual is not None:
            from .residual import ResidualWrapper

            env = ResidualWrapper(env, residual.baseline, residual.scale, residual.gains)
        if shaping:
            env = _shaped(env, float(shaping["distance"]), gamma)
        return Monitor(_lean_info(env))

    return thunk


_TRAINING_INFO_KEYS = ("position_error", "heading_error", "numerical_failure")


def _lean_info(env: Any) -> Any:
    """Keep only the scalar info keys in training: SB3's ``DummyVecEnv`` deep-copies every
    step's infos, and the full measurement dict made that ≈ 10 % of a PPO run."""
    import gymnasium as gym

    class LeanInfo(gym.Wrapper):  # type: ignore[type-arg]
        def reset(self, **kw: Any) -> Any:
            obs, info = self.env.reset(**kw)
            return obs, {k: info[k] for k in _TRAINING_INFO_KEYS if k in info}

        def step(self, action: Any) -> Any:
            obs, r, term, trunc, info = self.env.step(action)
            return obs, r, term, trunc, {k: info[k] for k in _TRAINING_INFO_KEYS if k in info}

    return LeanInfo(env)


def _shaped(env: Any, k: float, gamma: float) -> Any:
    """Potential-based shaping F = γ Φ(s') − Φ(s), Φ = −k ρ (``AgentConfig.reward_shaping``)."""
    import gymnasium as gym

    class DistanceShaping(gym.Wrapper):  # type: ignore[type-arg]
        def reset(self, **kw: Any) -> Any:
            obs, info = self.env.reset(**kw)
            self._phi = -k * float(info["position_error"])
            return obs, info

        def step(self, action: Any) -> Any:
            obs, r, term, trunc, info = self.env.step(action)
            err = info.get("position_error", math.nan)
            if math.isfinite(err):
                phi = 0.0 if term else -k * float(err)  # Φ(terminal) = 0
                r = float(r) + gamma * phi - self._phi
                self._phi = phi
            return obs, r, term, trunc, info

    return DistanceShaping(env)


def _schedule(value: Any) -> Any:
    from stable_baselines3.common.utils import LinearSchedule

    if isinstance(value, str) and value.startswith("lin_"):
        return LinearSchedule(float(value[4:]), 0.0, 1.0)
    return value


def _policy_kwargs(pk: Mapping[str, Any] | None) -> dict[str, Any]:
    import torch

    out = dict(pk or {})
    act = out.get("activation_fn")
    if isinstance(act, str):
        acts = {"tanh": torch.nn.Tanh, "relu": torch.nn.ReLU, "elu": torch.nn.ELU}
        if act not in acts:
            raise ValueError(
                f"policy_kwargs.activation_fn must be one of {sorted(acts)}, got {act!r}"
            )
        out["activation_fn"] = acts[act]
    return out


def build_model(cfg: AgentConfig, venv: Any, seed: int, tensorboard_log: str | None) -> Any:
    """The SB3 algorithm of ``cfg`` with its hyperparameters (values as SB3 takes them)."""
    import stable_baselines3 as sb3

    hp = dict(cfg.hyperparams)
    hp["policy_kwargs"] = _policy_kwargs(hp.get("policy_kwargs"))
    for key in ("learning_rate", "clip_range"):
        if key in hp:
            hp[key] = _schedule(hp[key])
    if "train_freq" in hp and isinstance(hp["train_freq"], list):
        hp["train_freq"] = (int(hp["train_freq"][0]), str(hp["train_freq"][1]))
    noise = hp.pop("action_noise", None)
    if noise is not None:
        from stable_baselines3.common.noise import NormalActionNoise

        sigma = float(noise.get("sigma", 0.1)) if isinstance(noise, Mapping) else float(noise)
        n = venv.action_space.shape[0]
        hp["action_noise"] = NormalActionNoise(np.zeros(n), sigma * np.ones(n))
    cls = {"ppo": sb3.PPO, "sac": sb3.SAC, "td3": sb3.TD3}[cfg.algo]
    try:
        return cls(
            "MlpPolicy",
            venv,
            seed=seed,
            verbose=0,
            device="cpu",
            tensorboard_log=tensorboard_log,
            **hp,
        )
    except TypeError as exc:
        raise TypeError(f"{cfg.algo} hyperparams: {exc}") from None


# -- evaluation -----------------------------------------------------------------------------
def snapshot_policy(model: Any, venv: Any, cfg: AgentConfig, task: str, name: str) -> AgentPolicy:
    """The current policy as a standalone :class:`AgentPolicy` (a copy of the network and of
    the normalisation statistics: cheap to deep-copy, as the evaluator does per episode)."""
    obs_rms, clip_obs, eps = None, 10.0, 1e-8
    if cfg.normalize.enabled and cfg.normalize.norm_obs:
        obs_rms = copy.deepcopy(venv.obs_rms)
        clip_obs, eps = float(venv.clip_obs), float(venv.epsilon)
    residual = None if cfg.residual is None else dataclasses.asdict(cfg.residual)
    return AgentPolicy(
        clone_policy(model.policy),
        obs_rms,
        clip_obs,
        eps,
        name=name,
        tasks=(task,),
        residual=residual,
    )


_SUMMARY_KEYS = (
    "rmse_pos_ss",
    "rmse_pos",
    "max_pos",
    "rmse_heading",
    "torque_rate",
    "effort",
    "saturation",
    "peak_slip",
    "success",
    "failed",
)


def evaluate_scenarios(
    policy: Any, env_id: str, train_kwargs: Mapping[str, Any], ev: EvalConfig
) -> dict[str, dict[str, float]]:
    """Mean metrics per evaluation scenario (``nh_envs.evaluation.evaluate``, held-out seeds);
    ``policy`` is a policy or a baseline's name."""
    from nh_envs.evaluation import evaluate

    if isinstance(policy, str):
        from baselines.plugin import BaselineFactory

        policy = BaselineFactory(policy)
    out: dict[str, dict[str, float]] = {}
    for name, over in ev.scenarios.items():
        kw = _merge(train_kwargs, over or {})
        kw = {k: v for k, v in kw.items() if v is not None or k != "randomize"}
        res = evaluate(
            policy,
            env_id,
            kw,
            episodes=ev.episodes,
            seed=ev.seed,
            n_jobs=1,
            keep_series=False,
            scenario=name,
        )
        rows = res.metrics()
        row = {k: float(np.mean([r[k] for r in rows])) if rows else math.nan for k in _SUMMARY_KEYS}
        row["episodes"] = float(len(rows))
        out[name] = row
    return out


def _make_callbacks(
    model: Any,
    venv: Any,
    cfg: AgentConfig,
    args: TrainArgs,
    env_id: str,
    env_kwargs: Mapping[str, Any],
    task: str,
    out: Path,
    history: list[dict[str, Any]],
) -> list[Any]:
    from stable_baselines3.common.callbacks import BaseCallback, CheckpointCallback

    callbacks: list[Any] = []
    n_envs = cfg.n_envs

    class PeriodicEval(BaseCallback):
        """Evaluates the current policy every ``freq`` env steps on held-out seeds."""

        def __init__(self, freq: int) -> None:
            super().__init__()
            self.freq = freq
            self.next_at = freq

        def _on_step(self) -> bool:
            if self.freq and self.num_timesteps >= self.next_at:
                self.next_at += self.freq
                pol = snapshot_policy(self.model, venv, cfg, task, "eval")
                res = evaluate_scenarios(pol, env_id, env_kwargs, cfg.eval)
                history.append({"timesteps": int(self.num_timesteps), "metrics": res})
                for sc, row in res.items():
                    for k in ("rmse_pos_ss", "torque_rate", "failed"):
                        self.logger.record(f"eval/{sc}/{k}", row[k])
            return True

    callbacks.append(PeriodicEval(cfg.eval.freq))
    if cfg.checkpoint_freq:
        ckdir = Path(args.checkpoint_dir) if args.checkpoint_dir else out / "checkpoints"
        callbacks.append(
            CheckpointCallback(
                save_freq=max(cfg.checkpoint_freq // n_envs, 1),
                save_path=str(ckdir),
                name_prefix="model",
                save_vecnormalize=cfg.normalize.enabled,
            )
        )
    return callbacks


# -- outputs --------------------------------------------------------------------------------
def versions() -> dict[str, str]:
    import gymnasium
    import stable_baselines3
    import torch

    import nh_envs

    return {
        "nh_envs": nh_envs.__version__,
        "stable_baselines3": stable_baselines3.__version__,
        "torch": torch.__version__,
        "gymnasium": gymnasium.__version__,
        "numpy": np.__version__,
        "python": platform.python_version(),
    }


def plot_learning_curve(
    path: Path,
    monitor_rows: Sequence[tuple[int, float]],
    history: Sequence[dict[str, Any]],
    title: str,
    compare: Mapping[str, Mapping[str, Mapping[str, float]]] | None = None,
) -> None:
    """Episode return against timesteps, and the evaluation's steady-state error (dashed: the
    comparison baselines on the same episodes)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(8, 3), dpi=80)
    if monitor_rows:
        t = np.array([r[0] for r in monitor_rows], dtype=float)
        r = np.array([r[1] for r in monitor_rows], dtype=float)
        axes[0].plot(t, r, ".", ms=2, alpha=0.3, color="C0")
        k = max(1, len(r) // 30)
        if len(r) >= k:
            smooth = np.convolve(r, np.ones(k) / k, mode="valid")
            axes[0].plot(t[k - 1 :], smooth, color="C0")
    axes[0].set_xlabel("env steps")
    axes[0].set_ylabel("training episode return")
    if history:
        ts = [h["timesteps"] for h in history]
        for i, sc in enumerate(history[0]["metrics"]):
            ys = [h["metrics"][sc]["rmse_pos_ss"] * 1000 for h in history]
            axes[1].plot(ts, ys, "o-", color=f"C{i}", label=sc)
            for b, res in (compare or {}).items():
                if sc in res:
                    axes[1].axhline(
                        res[sc]["rmse_pos_ss"] * 1000,
                        color=f"C{i}",
                        ls="--",
                        lw=0.8,
                        label=f"{b}: {sc}",
                    )
        axes[1].set_yscale("log")
        axes[1].legend(fontsize=7)
    axes[1].set_xlabel("env steps")
    axes[1].set_ylabel("eval rmse_pos_ss [mm]")
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def resolve_run(args: TrainArgs) -> tuple[AgentConfig, dict[str, Any], str]:
    """The effective config (file + command line) and env kwargs of a run."""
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
    cfg = dataclasses.replace(cfg, **over)
    env_kwargs = _merge(cfg.env_kwargs, args.env_kwargs)
    return cfg, env_kwargs, task


def train(args: TrainArgs) -> Path:
    """Run one training (module docstring); returns the output directory."""
    import torch
    from stable_baselines3.common.utils import set_random_seed
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    torch.set_num_threads(1)
    cfg, env_kwargs, task = resolve_run(args)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    name = args.name or out.resolve().name
    if args.tensorboard:
        try:
            import tensorboard  # noqa: F401
        except ImportError:
            raise ImportError(
                "--tensorboard needs the tensorboard package: pip install tensorboard"
            ) from None
    tb = str(out / "tb") if args.tensorboard else None

    set_random_seed(args.seed)
    gamma = float(cfg.hyperparams.get("gamma", 0.99))
    venv: Any = DummyVecEnv(
        [
            make_env_fn(args.env, env_kwargs, cfg.residual, cfg.reward_shaping, gamma)
            for _ in range(cfg.n_envs)
        ]
    )
    randomize = None
    try:
        randomize = venv.envs[0].unwrapped.randomize
    except AttributeError:
        pass
    nz = cfg.normalize
    if nz.enabled:
        venv = VecNormalize(
            venv,
            norm_obs=nz.norm_obs,
            norm_reward=nz.norm_reward,
            clip_obs=nz.clip_obs,
            clip_reward=nz.clip_reward,
            gamma=gamma,
        )
    model = build_model(cfg, venv, args.seed, tb)
    history: list[dict[str, Any]] = []
    callbacks = _make_callbacks(model, venv, cfg, args, args.env, env_kwargs, task, out, history)

    load_start = os.getloadavg()[0]
    t0, c0 = time.perf_counter(), time.process_time()
    model.learn(total_timesteps=cfg.timesteps, callback=callbacks, progress_bar=args.progress_bar)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0

    model.save(str(out / "model.zip"))
    if nz.enabled:
        venv.save(str(out / "vecnormalize.pkl"))
    monitor_rows = _monitor_rows(venv, cfg.n_envs)

    # the final evaluation: the trained policy, and the comparison baselines on the same seeds
    t1 = time.perf_counter()
    pol = snapshot_policy(model, venv, cfg, task, name)
    final = evaluate_scenarios(pol, args.env, env_kwargs, cfg.eval)
    history.append({"timesteps": int(model.num_timesteps), "metrics": final})
    compare = {b: evaluate_scenarios(b, args.env, env_kwargs, cfg.eval) for b in cfg.eval.baselines}
    eval_wall = time.perf_counter() - t1

    argv = list(args.argv) if args.argv is not None else sys.argv[1:]
    card = {
        "format": CARD_FORMAT,
        "name": name,
        "command": "nh-envs train " + shlex.join(argv),
        "algo": cfg.algo,
        "env_id": args.env,
        "task": task,
        "env_kwargs": _jsonable(env_kwargs),
        "randomize": _jsonable(randomize),
        "residual": None if cfg.residual is None else _jsonable(dataclasses.asdict(cfg.residual)),
        "seed": args.seed,
        "timesteps": int(model.num_timesteps),
        "n_envs": cfg.n_envs,
        "wall_time_s": round(wall, 1),
        "cpu_time_s": round(cpu, 1),  # this process's CPU time (the envs run in-process)
        # the machine's 1-minute load average at the start and the end of training (wall time
        # on a shared machine exceeds the CPU time when the load is above the core count)
        "load_average": [round(load_start, 2), round(os.getloadavg()[0], 2)],
        "cpu_count": os.cpu_count(),
        "steps_per_second": round(model.num_timesteps / max(wall, 1e-9), 1),
        "eval_wall_time_s": round(eval_wall, 1),
        "torch_threads": torch.get_num_threads(),
        "normalize": _jsonable(dataclasses.asdict(nz)) if nz.enabled else {"norm_obs": False},
        "config": cfg.to_dict(),
        "config_file": None if args.config is None else str(args.config),
        "versions": versions(),
        "eval_seeds": [cfg.eval.seed, cfg.eval.seed + cfg.eval.episodes - 1],
        "final_eval": _jsonable(final),
        "baseline_eval": _jsonable(compare),
        "eval_history": _jsonable(history),
        "train_episodes": [[t, round(r, 2)] for t, r in monitor_rows],  # (env steps, return)
        "created": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
    }
    (out / "card.json").write_text(json.dumps(card, indent=2) + "\n")
    plot_learning_curve(
        out / "learning_curve.png",
        monitor_rows,
        history,
        f"{name}: {cfg.algo} on {args.env}, seed {args.seed}",
        compare,
    )
    venv.close()
    return out


def _monitor_rows(venv: Any, n_envs: int) -> list[tuple[int, float]]:
    """(cumulative env steps at the episode's end, return) of every finished training episode."""
    base = venv.venv if hasattr(venv, "venv") else venv
    eps: list[tuple[float, int, float]] = []
    for env in base.envs:
        t_end = 0.0
        for r, ln, t in zip(
            env.get_episode_rewards(), env.get_episode_lengths(), env.get_episode_times()
        ):
            t_end = t
            eps.append((t_end, int(ln), float(r)))
    eps.sort()
    rows, total = [], 0
    for _, ln, r in eps:
        total += ln
        rows.append((total, r))
    return rows
