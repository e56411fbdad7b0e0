"""Controller cost: µs per control step of every registered baseline (printed, never asserted).

For each baseline of :data:`baselines.BASELINES` the script builds it on an env of a task it
runs (``fierro_lewis`` robot, ``"measurement"`` observation), records a short rollout's
observations, and times ``predict`` on them:

* single: a batch of one (``n = 1``), µs per call;
* batched: ``n = 64`` envs in one call, µs per env.

Targets (benchmarks.md / issue #4): ≤ 100 µs per step, ≤ 300 µs for ``nn_backstepping``
(and the NN variant of ``fierro_stabilization``, which runs the same network).

The MPC baselines (``nmpc``, ``nmpc_offset_free``) are measured differently (``--mpc``): one
closed-loop episode each on the nominal lemniscate (pioneer_p3dx, dt = 0.02 s, horizon 0.52 s),
the CPU time of every ``predict`` (one solve per control step), printed as the median and the
99th percentile against the 5 ms target (docs/benchmarks.md). CPU time, not wall time: on a
loaded machine the wall time of a solve is several times its CPU time. Without CasADi they are
skipped.

Run: ``python benchmarks/bench_controllers.py [--repeats R] [--only NAME ...] [--mpc]``.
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
#: the MPCs: timed per solve in closed loop (mpc_solve_times), not by time_per_step
MPC_BASELINES = ("nmpc", "nmpc_offset_free")
MPC_TARGET_MS = 5.0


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


def mpc_solve_times(name: str, steps: int = 1000) -> tuple[np.ndarray, float, int]:
    """CPU ms of each ``predict`` of the MPC ``name`` over one closed-loop episode on the
    nominal lemniscate, its steady-state error [m] and its solver failures."""
    env = gym.make(
        "nh_envs/Tracking-v0",
        observation="measurement",
        reference="lemniscate",
        scale=1.5,
        period=30.0,
        duration=steps * 0.02,
    )
    policy = baselines.make_baseline(name, env)
    obs, _ = env.reset(seed=1000)
    times, errs = [], []
    for k in range(steps):
        t0 = time.process_time()
        action, _ = policy.predict(obs[None, :], episode_start=np.array([k == 0]))
        times.append(time.process_time() - t0)
        obs, _, term, trunc, info = env.step(action[0])
        errs.append(info["position_error"])
        if term or trunc:
            break
    env.close()
    tail = np.asarray(errs[-len(errs) // 4 :])
    fails = int(policy.solver_failures.sum())  # type: ignore[attr-defined]
    return np.asarray(times) * 1e3, float(np.sqrt(np.mean(tail**2))), fails


def main_mpc(names: list[str]) -> None:
    ok, note = baselines.nmpc.casadi_available()
    if not ok:
        print(f"MPC baselines skipped: {note}")
        return
    print(
        f"{'MPC':<22} {'median [ms]':>12} {'p99 [ms]':>10} {'target':>8} {'ss err [mm]':>12} "
        f"{'failures':>9}  (CPU time per solve, nominal lemniscate, 1000 steps)"
    )
    for name in names:
        ms, ss, fails = mpc_solve_times(name)
        med, p99 = float(np.median(ms)), float(np.percentile(ms, 99))
        flag = "ok" if med <= MPC_TARGET_MS else "SLOW"
        print(
            f"{name:<22} {med:>12.2f} {p99:>10.2f} {MPC_TARGET_MS:>7.0f}  {ss * 1e3:>11.4f} "
            f"{fails:>9}  {flag}"
        )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--only", nargs="*", default=None, help="baseline names (default: all)")
    ap.add_argument("--mpc", action="store_true", help="only the MPC solve times")
    args = ap.parse_args()
    names = sorted(baselines.BASELINES) if not args.only else args.only
    mpcs = [n for n in names if n in MPC_BASELINES]
    if args.mpc:
        main_mpc(mpcs or list(MPC_BASELINES))
        return
    print(f"{'baseline':<22} {'n=1 [µs/step]':>14} {'n=64 [µs/env]':>14} {'target':>8}")
    for name in [n for n in names if n not in MPC_BASELINES]:
        policy, obs = _observations(name)
        single = time_per_step(policy, obs, 1, args.repeats)
        batched = time_per_step(policy, obs, 64, args.repeats)
        target = TARGET_US.get(name, DEFAULT_TARGET_US)
        flag = "ok" if single <= target else "SLOW"
        print(f"{name:<22} {single:>14.1f} {batched:>14.2f} {target:>7.0f}  {flag}")
    if mpcs:
        main_mpc(mpcs)


if __name__ == "__main__":
    main()
