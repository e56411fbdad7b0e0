"""PPO training speed, measured side by side in one process (ratios; never asserted).

SB3's PPO (``MlpPolicy``, ``n_steps=256``, ``batch_size=256``, ``n_epochs`` of
``agents/configs/ppo_tracking.yaml``, one torch thread) trains on

* ``nh-envs adapter``: ``nh_envs/Tracking-v0`` through :class:`agents.NativeVecEnv` (the
  batched native vector env; with ``randomize=`` in ``--env-kwargs`` its looped mode);
* ``nh-envs DummyVecEnv``: the same env through SB3's ``DummyVecEnv`` of single envs, as
  ``agents.training.envs.make_env_fn`` builds them (``Monitor(LeanInfo(gym.make(...)))``);
* ``Pendulum-v1 DummyVecEnv``: Gymnasium's ``Pendulum-v1`` through ``DummyVecEnv`` of
  ``Monitor``-wrapped envs (SB3's ``make_vec_env``),

at each ``--n-envs`` (default 8 and 64). The table gives training env-steps/s and the ratio to
Pendulum at the same number of envs (target: adapter ≥ 1.0, docs/benchmarks.md), also per CPU
second of this process (steadier when other processes share the cores). Each rate is the best
of ``--rounds`` measurements (the rows interleaved), after one warm-up iteration; with more
than one round, each round's CPU ratio is printed too (the spread of the measurement).

Run: ``python benchmarks/bench_training.py [--seconds S | --timesteps N | --quick]
[--n-envs 8 64] [--env-kwargs JSON]``.
"""

from __future__ import annotations

import argparse
import json
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import torch
import yaml
from stable_baselines3 import PPO
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv

import nh_envs  # noqa: F401
from agents.training.envs import make_env_fn
from agents.wrappers.vec_env import NativeVecEnv

ENV_ID = "nh_envs/Tracking-v0"
N_STEPS = 256
BATCH = 256
_CONFIG = Path(__file__).resolve().parents[1] / "agents" / "configs" / "ppo_tracking.yaml"
N_EPOCHS = int(yaml.safe_load(_CONFIG.read_text())["hyperparams"]["n_epochs"])


def _venvs(env_kwargs: dict[str, Any]) -> dict[str, Callable[[int], VecEnv]]:
    return {
        "nh-envs adapter": lambda n: NativeVecEnv(ENV_ID, n, **env_kwargs),
        "nh-envs DummyVecEnv": lambda n: DummyVecEnv(
            [make_env_fn(ENV_ID, env_kwargs, None) for _ in range(n)]
        ),
        "Pendulum-v1 DummyVecEnv": lambda n: make_vec_env("Pendulum-v1", n_envs=n, seed=0),
    }


class _Run:
    """One PPO model on one venv, trained on in chunks of whole iterations."""

    def __init__(self, venv: VecEnv) -> None:
        self.n = venv.num_envs
        self.model = PPO(
            "MlpPolicy",
            venv,
            n_steps=N_STEPS,
            batch_size=BATCH,
            n_epochs=N_EPOCHS,
            seed=0,
            device="cpu",
            verbose=0,
        )
        self.model.learn(N_STEPS * self.n)  # warm-up: one rollout and one update

    def rate(self, seconds: float | None, timesteps: int | None) -> tuple[float, float]:
        """Training env-steps per wall second and per CPU second of this process, over
        ``timesteps`` (whole iterations) or ``seconds``."""
        chunk = N_STEPS * self.n
        done, t0, c0 = 0, time.perf_counter(), time.process_time()
        while True:
            self.model.learn(chunk, reset_num_timesteps=False)
            done += chunk
            wall = time.perf_counter() - t0
            if (timesteps is not None and done >= timesteps) or (
                seconds is not None and wall >= seconds
            ):
                return done / wall, done / (time.process_time() - c0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    group = ap.add_mutually_exclusive_group()
    group.add_argument("--seconds", type=float, default=None, help="time per measurement")
    group.add_argument("--timesteps", type=int, default=None, help="env steps per measurement")
    group.add_argument(
        "--quick", action="store_true", help="one iteration per measurement (a quick look)"
    )
    ap.add_argument("--rounds", type=int, default=2, help="measurements per row (best kept)")
    ap.add_argument("--n-envs", type=int, nargs="+", default=[8, 64])
    ap.add_argument("--env-kwargs", default="{}", help="JSON kwargs of the nh-envs rows")
    args = ap.parse_args()
    torch.set_num_threads(1)
    seconds, timesteps = args.seconds, args.timesteps
    if args.quick:
        timesteps = 1
    elif seconds is None and timesteps is None:
        seconds = 20.0
    env_kwargs = json.loads(args.env_kwargs)
    makers = _venvs(env_kwargs)
    print(
        f"PPO MlpPolicy, n_steps {N_STEPS}, batch {BATCH}, n_epochs {N_EPOCHS}, 1 torch thread; "
        f"{ENV_ID} kwargs {env_kwargs}"
    )
    head = "".join(f"{f'{n} envs: steps/s':>20}{'/ Pendulum':>12}{'(cpu)':>8}" for n in args.n_envs)
    print(f"{'':<26}{head}")
    wall: dict[str, dict[int, float]] = {name: {} for name in makers}
    cpu: dict[str, dict[int, float]] = {name: {} for name in makers}
    per_round: dict[str, dict[int, list[float]]] = {name: {} for name in makers}
    for n in args.n_envs:
        runs = {name: _Run(make(n)) for name, make in makers.items()}
        for _ in range(args.rounds):
            for name, run in runs.items():
                w, c = run.rate(seconds, timesteps)
                wall[name][n] = max(wall[name].get(n, 0.0), w)
                cpu[name][n] = max(cpu[name].get(n, 0.0), c)
                per_round[name].setdefault(n, []).append(c)
        for run in runs.values():
            run.model.get_env().close()
    ref = "Pendulum-v1 DummyVecEnv"
    for name in makers:
        cells = ""
        for n in args.n_envs:
            r_wall = wall[name][n] / wall[ref][n]
            r_cpu = cpu[name][n] / cpu[ref][n]
            cells += f"{wall[name][n]:>20,.0f}{r_wall:>12.2f}{r_cpu:>8.2f}"
        print(f"{name:<26}{cells}")
    print("(cpu): the ratio of steps per CPU second of this process (steadier on a shared machine)")
    if args.rounds > 1:  # the spread: each round's ratio (the rows of a round run back to back)
        print("per-round (cpu) ratios to Pendulum, round by round:")
        for name in makers:
            if name == ref:
                continue
            cells = "".join(
                f"  {n} envs: "
                + " ".join(f"{a / b:.2f}" for a, b in zip(per_round[name][n], per_round[ref][n]))
                for n in args.n_envs
            )
            print(f"  {name:<24}{cells}")


if __name__ == "__main__":
    main()
