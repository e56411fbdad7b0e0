"""Controller cost: µs per control step of every registered baseline (printed, never asserted).

For each baseline of :data:`baselines.BASELINES` the script builds it on an env of a task it
runs (``fierro_lewis`` robot, ``"measurement"`` observation), records a short rollout's
observations, and times ``predict`` on them:

* single: a batch of one (``n = 1``), µs per call;
* batched: ``n = 64`` envs in one call, µs per env.

Targets (benchmarks.md / issue #4): ≤ 100 µs per step, ≤ 300 µs for ``nn_backstepping``
(and the NN variant of ``fierro_stabilization``, which runs the same network).

Run: ``python benchmarks/bench_controllers.py [--repeats R] [--only NAME ...]``.
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

import baselines
import nh_envs  # noqa: F401  (registers the ids)

#: env id per task the baselines run (fierro_lewis: a robot every paper controller can drive;
#: path following keeps the default pioneer_p3dx, which has the look-ahead 003's law needs)
TASK_ENVS: dict[str, tuple[str, dict]] = {
    "tracking": ("nh_envs/Tracking-v0", {"robot": "fierro_lewis"}),
    "parking": ("nh_envs/FierroLewis1997Parking-v0", {}),
    "path_following": ("nh_envs/PathFollowing-v0", {}),
}
#: µs-per-step targets (printed next to the measurement)
TARGET_US = {"nn_backstepping": 300.0, "fierro_stabilization": 300.0}
DEFAULT_TARGET_US = 100.0


def _observations(name: str, steps: int = 200) -> tuple[baselines.Baseline, np.ndarray]:
    cls = baselines.BASELINES[name]
    env_id, kw = TASK_ENVS[cls.tasks[0]]
    env = gym.make(env_id, observation="measurement", **kw)
    policy = baselines.make_baseline(name, env)
    obs, _ = env.reset(seed=0)
    rows = []
    for _ in range(steps):
        rows.append(obs)
        action, _ = policy.predict(obs)
        obs, _, term, trunc, _ = env.step(action)
        if term or trunc:
            obs, _ = env.reset()
    env.close()
    return baselines.make_baseline(name, env), np.asarray(rows)


def time_per_step(policy: baselines.Baseline, obs: np.ndarray, n: int, repeats: int) -> float:
    """Best-of-``repeats`` µs per env-step of ``predict`` on batches of ``n`` envs.

    CPU time of this process (``time.process_time``), so other processes sharing the machine do
    not inflate it (they still cost cache; run on a quiet machine for the final figures).
    """
    batches = [np.repeat(o[None, :], n, axis=0) for o in obs]
    policy.predict(batches[0])  # builds the per-env state for n envs
    best = float("inf")
    for _ in range(repeats):
        t0 = time.process_time()
        for b in batches:
            policy.predict(b)
        best = min(best, (time.process_time() - t0) / len(batches))
    return best * 1e6 / n


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--only", nargs="*", default=None, help="baseline names (default: all)")
    args = ap.parse_args()
    names = sorted(baselines.BASELINES) if not args.only else args.only
    print(f"{'baseline':<22} {'n=1 [µs/step]':>14} {'n=64 [µs/env]':>14} {'target':>8}")
    for name in names:
        policy, obs = _observations(name)
        single = time_per_step(policy, obs, 1, args.repeats)
        batched = time_per_step(policy, obs, 64, args.repeats)
        target = TARGET_US.get(name, DEFAULT_TARGET_US)
        flag = "ok" if single <= target else "SLOW"
        print(f"{name:<22} {single:>14.1f} {batched:>14.2f} {target:>7.0f}  {flag}")


if __name__ == "__main__":
    main()
