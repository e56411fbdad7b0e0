"""Stress run of the numerical-failure contract: many steps over every plant, robot and regime.

Every plant (rigid, flexible, pymunk), every preset robot, ``dt`` ∈ {0.001, 0.02, 0.2}, the
shaft friction of the preset and up to 10 N m s (``friction=(c_v, c_c)``), each driven by five
action patterns: standstill, reversal (full forward, then full reverse every 50 steps),
full-torque spin (opposite wheels), bang-bang (random ±1 per wheel) and uniform random. The
single env (the scalar fast path) and the native vector env (one row per pattern) both run;
the episodes never end by losing the reference (``max_error=1e9``), only by time or by a
numerical failure.

It counts the steps, the episodes, the flagged numerical failures
(``info["numerical_failure"]``), the observations or rewards that are not finite *without*
the flag (must be 0) and the uncaught exceptions (must be 0), and prints them as a table.

Run: ``python benchmarks/stress.py [--steps 1000000] [--seed 0]``; the exit status is 1 when an
unflagged non-finite observation or an exception occurred. ``tests/test_failure.py`` runs a
few thousand steps of it in the default tests.
"""

from __future__ import annotations

import argparse
import importlib.util
import itertools
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field

import gymnasium as gym
import numpy as np

import nh_envs  # noqa: F401
from nh_envs.params import PRESETS

PATTERNS = ("standstill", "reversal", "spin", "bang_bang", "random")
DTS = (0.001, 0.02, 0.2)
FRICTIONS = (None, (0.1, 0.05), (1.0, 0.5), (10.0, 0.0), (10.0, 10.0))
EPISODE_STEPS = 500  # the time limit of an episode, in steps


def plants() -> tuple[str, ...]:
    """The plants to stress (pymunk only when it is installed)."""
    have_pymunk = importlib.util.find_spec("pymunk") is not None
    return ("rigid", "flexible", "pymunk") if have_pymunk else ("rigid", "flexible")


def action(pattern: str, k: int, rng: np.random.Generator) -> np.ndarray:
    """The action of ``pattern`` at step ``k`` (float32, the env's action dtype)."""
    if pattern == "standstill":
        a = (0.0, 0.0)
    elif pattern == "reversal":
        a = (1.0, 1.0) if (k // 50) % 2 == 0 else (-1.0, -1.0)
    elif pattern == "spin":
        a = (1.0, -1.0)
    elif pattern == "bang_bang":
        a = tuple(np.sign(rng.uniform(-1.0, 1.0, 2)))
    else:
        a = tuple(rng.uniform(-1.0, 1.0, 2))
    return np.asarray(a, dtype=np.float32)


@dataclass
class Counts:
    """What one group of runs saw."""

    steps: int = 0
    episodes: int = 0
    failures: int = 0  # flagged numerical failures
    unflagged: int = 0  # non-finite observation or reward without the flag (must be 0)
    exceptions: int = 0  # uncaught exceptions (must be 0)
    messages: list[str] = field(default_factory=list)

    def add(self, other: Counts) -> None:
        self.steps += other.steps
        self.episodes += other.episodes
        self.failures += other.failures
        self.unflagged += other.unflagged
        self.exceptions += other.exceptions
        self.messages += other.messages


def _kwargs(plant: str, robot: str, dt: float, friction: tuple[float, float] | None) -> dict:
    kw: dict = {
        "plant": plant,
        "robot": robot,
        "dt": dt,
        "duration": EPISODE_STEPS * dt,
        "max_error": 1e9,
    }
    if friction is not None:
        kw["friction"] = friction
    return kw


def run_single(kw: dict, pattern: str, steps: int, seed: int) -> Counts:
    """``steps`` steps of one single env (``gym.make``, the scalar fast path)."""
    c = Counts()
    rng = np.random.default_rng(seed)
    env = gym.make("nh_envs/Tracking-v0", disable_env_checker=True, **kw)
    env.reset(seed=seed)
    k = 0
    for _ in range(steps):
        try:
            obs, r, te, tr, info = env.step(action(pattern, k, rng))
        except Exception as exc:  # the contract: never
            c.exceptions += 1
            c.messages.append(f"single {kw} {pattern}: {type(exc).__name__}: {exc}")
            env.reset(seed=int(rng.integers(2**31)))
            k = 0
            continue
        c.steps += 1
        k += 1
        flagged = bool(info["numerical_failure"])
        c.failures += flagged
        finite = bool(np.all(np.isfinite(obs)) and np.isfinite(r))
        if not flagged:
            finite = finite and bool(np.all(np.isfinite(info["measurement_vector"])))
        if not finite and not flagged:
            c.unflagged += 1
            c.messages.append(f"single {kw} {pattern}: unflagged non-finite step {k}")
        if te or tr:
            c.episodes += 1
            env.reset(seed=int(rng.integers(2**31)))
            k = 0
    env.close()
    return c


def run_vector(kw: dict, steps: int, seed: int) -> Counts:
    """``steps`` env-steps of the native vector env, one row per action pattern."""
    c = Counts()
    n = len(PATTERNS)
    rng = np.random.default_rng(seed)
    venv = gym.make_vec(
        "nh_envs/Tracking-v0", num_envs=n, vectorization_mode="vector_entry_point", **kw
    )
    venv.reset(seed=seed)
    k = np.zeros(n, dtype=np.int64)
    for _ in range(max(1, steps // n)):
        acts = np.stack([action(p, int(k[i]), rng) for i, p in enumerate(PATTERNS)])
        try:
            obs, r, te, tr, info = venv.step(acts)
        except Exception as exc:  # the contract: never
            c.exceptions += 1
            c.messages.append(f"vector {kw}: {type(exc).__name__}: {exc}")
            venv.reset(seed=int(rng.integers(2**31)))
            k[:] = 0
            continue
        c.steps += n
        k += 1
        flagged = np.asarray(info["numerical_failure"], dtype=bool)
        c.failures += int(flagged.sum())
        finite = np.all(np.isfinite(obs), axis=1) & np.isfinite(r)
        finite &= np.all(np.isfinite(info["measurement_vector"]), axis=1) | flagged
        bad = ~finite & ~flagged
        if bad.any():
            c.unflagged += int(bad.sum())
            c.messages.append(f"vector {kw}: unflagged non-finite rows {np.flatnonzero(bad)}")
        done = te | tr
        c.episodes += int(done.sum())
        k[done] = 0
    venv.close()
    return c


Config = tuple[str, str, float, "tuple[float, float] | None"]


def configs(plant_names: tuple[str, ...]) -> list[Config]:
    """Every ``(plant, robot, dt, friction)`` of the plants."""
    return list(itertools.product(plant_names, sorted(PRESETS), DTS, FRICTIONS))


def stress(
    steps: int = 1_000_000,
    seed: int = 0,
    plant_names: tuple[str, ...] | None = None,
    log: Callable[[str], None] | None = None,
    grid: list[Config] | None = None,
) -> dict[tuple[str, str], Counts]:
    """Run about ``steps`` steps spread evenly over every configuration ``(plant, robot, dt,
    friction)`` of ``grid`` (default: every plant, preset, dt and friction), half in the single
    env and half in the vector env; returns the counts per ``(plant, mode)``."""
    if grid is None:
        grid = configs(plants() if plant_names is None else plant_names)
    per = max(1, steps // (2 * len(grid)))  # steps per configuration and mode
    out: dict[tuple[str, str], Counts] = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # infeasible references at high friction: expected
        for i, (plant, robot, dt, friction) in enumerate(grid):
            kw = _kwargs(plant, robot, dt, friction)
            single = Counts()
            for j, pattern in enumerate(PATTERNS):
                share = per // len(PATTERNS) + (j < per % len(PATTERNS))
                single.add(run_single(kw, pattern, share, seed + 31 * i + j))
            out.setdefault((plant, "single"), Counts()).add(single)
            out.setdefault((plant, "vector"), Counts()).add(run_vector(kw, per, seed + 7 * i))
            if log is not None and (i + 1) % 20 == 0:
                log(f"  {i + 1}/{len(grid)} configurations")
    return out


def table(counts: dict[tuple[str, str], Counts]) -> str:
    head = ("plant", "env", "steps", "episodes", "flagged", "unflagged non-finite", "exceptions")
    rows = [head]
    total = Counts()
    for (plant, mode), c in sorted(counts.items()):
        total.add(c)
        rows.append(
            (plant, mode, *map(str, (c.steps, c.episodes, c.failures, c.unflagged, c.exceptions)))
        )
    rows.append(
        (
            "all",
            "",
            *map(
                str,
                (total.steps, total.episodes, total.failures, total.unflagged, total.exceptions),
            ),
        )
    )
    widths = [max(len(r[j]) for r in rows) for j in range(len(head))]
    lines = [
        "  ".join(v.ljust(w) if j < 2 else v.rjust(w) for j, (v, w) in enumerate(zip(r, widths)))
        for r in rows
    ]
    lines.insert(1, "-" * len(lines[0]))
    return "\n".join(lines)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=float, default=1e6, help="total steps (default 1e6)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--plants", nargs="*", default=None, help="default: every installed plant")
    args = ap.parse_args()
    names = tuple(args.plants) if args.plants else None
    t0 = time.perf_counter()
    counts = stress(int(args.steps), args.seed, names, log=print)
    print(table(counts))
    print(f"{time.perf_counter() - t0:.0f} s")
    bad = [m for c in counts.values() for m in c.messages]
    for m in bad[:20]:
        print(m)
    return 1 if any(c.unflagged or c.exceptions for c in counts.values()) else 0


if __name__ == "__main__":
    raise SystemExit(main())
