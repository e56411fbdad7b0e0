"""Compute benchmark of the flexible (ε-slip) plant (docs/benchmarks.md).

Prints, in one run (ratios measured side by side; no assertions on time):

* the flexible/rigid step-time ratio, single env (``step_scalar``) and batched (N = 1024), at
  ε ∈ {3e-5, 1e-3, 1e-2}, with the default substeps (2) and with 4 (target ≤ 2×);
* the speed-up over ``solve_ivp(method="Radau", rtol=1e-9)`` for the same 10 s open-loop run
  (torques held over each 0.02 s period) and the errors reached (target ≥ 100×).

Run: ``.venv/bin/python benchmarks/bench_flexible.py [--quick]``.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

from nh_envs.dynamics import flexible as fx
from nh_envs.dynamics import rigid
from nh_envs.dynamics.flexible import FlexibleParams, FlexiblePlant
from nh_envs.dynamics.plant import RigidPlant
from nh_envs.params import PRESETS

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from oracles import flexible_reference_solution  # noqa: E402  (the tests' Radau oracle)

P = PRESETS["pioneer_p3dx"]
DT = 0.02


def _smooth(t: float, t0: float, t1: float) -> float:
    x = min(max((t - t0) / (t1 - t0), 0.0), 1.0)
    return x * x * (3.0 - 2.0 * x)


def torque_profile(duration: float = 10.0) -> np.ndarray:
    """The tests' open-loop profile: accelerate, turn, straighten, brake and reverse, turn."""

    def vel(t: float) -> tuple[float, float]:
        v = 0.8 * _smooth(t, 0.0, 2.0) - 1.4 * _smooth(t, 6.0, 8.5)
        w = 1.2 * _smooth(t, 2.5, 3.5) - 1.2 * _smooth(t, 4.5, 5.5) - 0.8 * _smooth(t, 8.0, 9.0)
        return v, w

    out, e = [], 1e-5
    for k in range(int(round(duration / DT))):
        t = (k + 0.5) * DT
        (v, w), (v1, w1), (v0, w0) = vel(t), vel(t + e), vel(t - e)
        out.append(
            rigid.inverse_dynamics(v, w, (v1 - v0) / (2 * e), (w1 - w0) / (2 * e), P, m=math)
        )
    return rigid.saturate(np.array(out), P)


def _time(fn, n: int, repeats: int) -> float:
    best = math.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(n):
            fn()
        best = min(best, (time.perf_counter() - t0) / n)
    return best


def step_ratios(quick: bool) -> None:
    n, reps = (2000, 3) if quick else (10000, 5)
    rig = RigidPlant()
    s_r = (0.1, 0.2, 0.3, 0.0, 0.0, 0.6, 0.4)
    tau, dist = (1.0, 0.4), (0.0, 0.0)
    print("step time, single env (step_scalar), pioneer_p3dx, dt = 0.02 s")
    print(f"{'eps':>8} {'substeps':>8} {'rigid us':>9} {'flex us':>9} {'ratio':>6}")
    for eps in (3e-5, 1e-3, 1e-2):
        for ns in (None, 4):
            fl = FlexiblePlant(ns, epsilon=eps)
            s_f = tuple(
                float(c) for c in fl.initial_state([[0.1, 0.2, 0.3]], [[0.6, 0.4]], P)[0][0]
            )
            # interleave the two measurements so that machine noise hits both
            tr = _time(lambda: rig.step_scalar(s_r, tau, dist, P, DT), n, reps)
            tf = _time(lambda fl=fl, s_f=s_f: fl.step_scalar(s_f, tau, dist, P, DT), n, reps)
            tr = min(tr, _time(lambda: rig.step_scalar(s_r, tau, dist, P, DT), n, reps))
            print(
                f"{eps:8.0e} {fl.n_substeps(P):8d} {tr * 1e6:9.1f} {tf * 1e6:9.1f} {tf / tr:6.2f}"
            )
    N = 1024
    rng = np.random.default_rng(0)
    pose, vel = rng.normal(size=(N, 3)), rng.uniform(-1, 1, size=(N, 2))
    tq = rng.uniform(-1, 1, size=(N, 2))
    d = np.zeros((N, 2))
    xr, _ = rig.initial_state(pose, vel, P)
    nb = 100 if quick else 400
    print(f"\nstep time, batched N = {N}")
    print(f"{'eps':>8} {'substeps':>8} {'rigid us':>9} {'flex us':>9} {'ratio':>6}")
    for eps in (3e-5, 1e-3, 1e-2):
        for ns in (None, 4):
            fl = FlexiblePlant(ns, epsilon=eps)
            xf, _ = fl.initial_state(pose, vel, P)
            tr = _time(lambda: rig.step(xr, tq, d, P, DT), nb, reps)
            tf = _time(lambda fl=fl, xf=xf: fl.step(xf, tq, d, P, DT), nb, reps)
            tr = min(tr, _time(lambda: rig.step(xr, tq, d, P, DT), nb, reps))
            print(
                f"{eps:8.0e} {fl.n_substeps(P):8d} {tr * 1e6:9.1f} {tf * 1e6:9.1f} {tf / tr:6.2f}"
            )


def radau_speedup(quick: bool) -> None:
    duration = 2.0 if quick else 10.0
    tau = torque_profile(duration)
    print(f"\nagainst solve_ivp(Radau, rtol=1e-9, atol=1e-10), {duration:g} s, dt = {DT}")
    print(
        f"{'eps':>8} {'substeps':>8} {'radau s':>8} {'flex s':>8} {'speed-up':>9} "
        f"{'pos err m':>10} {'slip err %':>10}"
    )
    for eps in (1e-4, 1e-3, 1e-2):
        fp = FlexibleParams(epsilon=eps)
        s0 = fx.initial_state([0, 0, 0], [0, 0], P)[0]
        t0 = time.perf_counter()
        ref, _ = flexible_reference_solution(s0, tau, P, fp, DT)
        t_ref = time.perf_counter() - t0
        s_ref = np.stack(fx.slip_velocities(*(ref[:, k] for k in range(5, 10)), P), 1)
        for ns in (None, 4):
            fl = FlexiblePlant(ns, epsilon=eps)

            def sim(fl: FlexiblePlant = fl, s0: np.ndarray = s0) -> np.ndarray:
                s = tuple(float(c) for c in s0)
                out = [s]
                for k in range(tau.shape[0]):
                    s, _ = fl.step_scalar(s, (tau[k, 0], tau[k, 1]), (0.0, 0.0), P, DT)
                    out.append(s)
                return np.array(out)

            t_f = min(_time(sim, 1, 1) for _ in range(3))
            got = sim()
            pos = np.max(np.hypot(*(got[:, :2] - ref[:, :2]).T))
            s_got = np.stack(fx.slip_velocities(*(got[:, k] for k in range(5, 10)), P), 1)
            mask = np.abs(s_ref) > 1e-6
            rel = np.max(np.abs(s_got - s_ref)[mask] / np.abs(s_ref)[mask]) * 100
            print(
                f"{eps:8.0e} {fl.n_substeps(P):8d} {t_ref:8.2f} {t_f:8.4f} {t_ref / t_f:9.0f} "
                f"{pos:10.2e} {rel:10.2f}"
            )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer repeats, a 2 s Radau run")
    args = ap.parse_args()
    step_ratios(args.quick)
    radau_speedup(args.quick)


if __name__ == "__main__":
    main()
