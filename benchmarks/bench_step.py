"""Simulator speed, measured side by side in one process (ratios; never asserted).

* single env: steps/s of ``gym.make("nh_envs/Tracking-v0")`` (default wrappers, rigid plant)
  and its ratio to Gymnasium's ``Pendulum-v1`` (target ≥ 1.0, benchmarks.md);
* native vector env: env-steps/s at N = 1, 64, 1024, 16384 (target ≥ 1e6 at N = 1024);
* the pymunk plant (when pymunk is installed): single-env steps/s as a ratio to the rigid
  plant's, and its vector env at N = 64 (one pymunk space per sub-env, stepped in a loop).

Run: ``python benchmarks/bench_step.py [--seconds S] [--plants rigid pymunk]``.
"""

from __future__ import annotations

import argparse
import importlib.util
import time
from collections.abc import Callable

import gymnasium as gym
import numpy as np

import nh_envs  # noqa: F401


def _rate(step: Callable[[], int], seconds: float) -> float:
    """Best-of-3 rate of ``step`` (which returns how many env-steps it made)."""
    best = 0.0
    for _ in range(3):
        n, t0 = 0, time.perf_counter()
        while time.perf_counter() - t0 < seconds / 3:
            n += step()
        best = max(best, n / (time.perf_counter() - t0))
    return best


def single_env_rate(env_id: str, seconds: float, **kwargs) -> float:
    env = gym.make(env_id, **kwargs)
    env.reset(seed=0)
    a = np.asarray(env.action_space.sample()) * 0 + 0.1
    a = a.astype(env.action_space.dtype)

    def step() -> int:
        for _ in range(100):
            _, _, te, tr, _ = env.step(a)
            if te or tr:
                env.reset()
        return 100

    for _ in range(200):
        step()
    return _rate(step, seconds)


def vector_env_rate(env_id: str, n: int, seconds: float, **kwargs) -> float:
    venv = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", **kwargs)
    venv.reset(seed=0)
    a = np.full((n, 2), 0.1, dtype=np.float32)

    def step() -> int:
        venv.step(a)
        return n

    step()
    return _rate(step, seconds)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=3.0, help="time per measurement")
    default_plants = ["rigid"] + (["pymunk"] if importlib.util.find_spec("pymunk") else [])
    ap.add_argument("--plants", nargs="+", default=default_plants, help="plants to measure")
    args = ap.parse_args()
    s = args.seconds
    pend = single_env_rate("Pendulum-v1", s)
    print(f"{'single env':<40}{'steps/s':>12}{'ratio to Pendulum-v1':>24}")
    print(f"{'Pendulum-v1':<40}{pend:>12,.0f}{1.0:>24.2f}")
    rates = {}
    for plant in args.plants:
        r = single_env_rate("nh_envs/Tracking-v0", s, plant=plant)
        rates[plant] = r
        print(f"{'nh_envs/Tracking-v0 plant=' + plant:<40}{r:>12,.0f}{r / pend:>24.2f}")
    if len(rates) > 1:
        for plant, r in rates.items():
            if plant != "rigid":
                print(f"  {plant}/rigid steps/s ratio: {r / rates.get('rigid', r):.2f}")
    print()
    print(f"{'vector env (rigid)':<40}{'env-steps/s':>12}")
    for n in (1, 64, 1024, 16384):
        r = vector_env_rate("nh_envs/Tracking-v0", n, s)
        print(f"{'N = ' + str(n):<40}{r:>12,.0f}")
    if "pymunk" in args.plants:
        r = vector_env_rate("nh_envs/Tracking-v0", 64, s, plant="pymunk")
        print(f"{'N = 64, plant=pymunk':<40}{r:>12,.0f}")


if __name__ == "__main__":
    main()
