"""The nonlinear MPC baselines (baselines/nmpc.py, baselines/nmpc_casadi.py)."""

from __future__ import annotations

import importlib.util
import math
import warnings

import gymnasium as gym
import numpy as np
import pytest

import baselines
import nh_envs  # noqa: F401
from baselines import nmpc as nmpc_mod
from nh_envs.dynamics import rigid
from nh_envs.params import get_robot

casadi = pytest.importorskip("casadi")

from baselines import nmpc_casadi  # noqa: E402


def _env(**kw):
    base = {"reference": "circle", "radius": 1.0, "speed": 0.5, "duration": 20.0}
    return gym.make("nh_envs/Tracking-v0", observation="measurement", **{**base, **kw})


@pytest.mark.parametrize("robot", ["pioneer_p3dx", "fierro_lewis"])
@pytest.mark.parametrize("friction", [False, True])
def test_casadi_model_equals_rigid_step(robot, friction):
    """One CasADi step of the prediction model is the rigid plant's step (1e-12)."""
    p = get_robot(robot)
    if friction:
        p = p.replace(viscous_friction=0.02, coulomb_friction=0.1)
    s = (0.3, -0.2, 0.7, 0.4, -0.3)
    tau = (0.8 * p.torque_limit, -0.3 * p.torque_limit)
    dt, n_sub = 0.02, 8 if friction else 1
    sym = casadi.SX.sym("s", 5)
    u = casadi.SX.sym("u", 2)
    f = casadi.Function(
        "f",
        [sym, u],
        [
            casadi.vertcat(
                *nmpc_casadi.model_step(tuple(sym[i] for i in range(5)), u[0], u[1], p, dt, n_sub)
            )
        ],
    )
    got = np.asarray(f(s, tau), dtype=float).ravel()
    full = np.array([[s[0], s[1], s[2], 0.0, 0.0, s[3], s[4]]])
    want = rigid.step(full, np.array([tau]), p, dt, n_sub)[0, [0, 1, 2, 5, 6]]
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)


def _rollout(name, env, steps, seed=1000, **gains):
    pol = baselines.make_baseline(name, env, **gains)
    obs, _ = env.reset(seed=seed)
    errs = []
    for k in range(steps):
        a, _ = pol.predict(obs[None, :], episode_start=np.array([k == 0]))
        obs, _, term, trunc, info = env.step(a[0])
        errs.append(info["position_error"])
        if term or trunc:
            break
    return pol, np.asarray(errs)


@pytest.mark.slow
def test_nmpc_drives_nominal_circle_below_1mm():
    """Nominal model, no noise: the circle's steady-state error is < 1 mm."""
    env = _env(duration=10.0)
    pol, errs = _rollout("nmpc", env, 500)
    assert errs.size == 500
    ss = float(np.sqrt(np.mean(errs[-125:] ** 2)))
    assert ss < 1e-3, ss
    assert pol.solver_failures.tolist() == [0]


def test_nmpc_short_circle_converges():
    """A short run (fast test): the error falls from the start offset and stays small."""
    env = _env(duration=3.0)
    pol, errs = _rollout("nmpc", env, 150)
    assert errs[-1] < 1e-3 and errs[-1] < errs[0]
    assert pol.solver_failures.tolist() == [0]


def test_observer_converges_to_constant_torque_offset():
    """A constant generalised disturbance (d_v, d_ω) is a constant wheel-torque offset
    B̄⁻¹ (d_v, d_ω); nmpc_offset_free's observer finds it within 10 %."""
    d = (2.0, 0.3)
    env = _env(duration=4.0, disturbance={"kind": "constant", "amplitude": list(d)})
    pol, _ = _rollout("nmpc_offset_free", env, 150)
    p = env.unwrapped.nominal_robot
    want = np.array(rigid.wheel_torques(d[0], d[1], p))
    got = pol.disturbance_estimate[0]
    assert np.all(np.abs(got - want) <= 0.1 * np.abs(want)), (got, want)


def test_nmpc_without_offset_keeps_zero_estimate():
    env = _env(duration=1.0)
    pol, _ = _rollout("nmpc", env, 10)
    assert np.all(pol.disturbance_estimate == 0.0)


def test_forced_solver_failure_is_handled():
    """An iteration limit of 1: no raise, the failures counted, one warning per episode, and
    a finite action (the shifted plan or zero)."""
    env = _env(duration=1.0)
    pol = baselines.make_baseline("nmpc", env, max_iter=1)
    obs, _ = env.reset(seed=1000)
    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always")
        for k in range(5):
            a, _ = pol.predict(obs[None, :], episode_start=np.array([k == 0]))
            assert np.all(np.isfinite(a))
            obs, *_ = env.step(a[0])
    mine = [w for w in rec if "MPC solve failed" in str(w.message)]
    assert len(mine) == 1
    assert pol.solver_failures.tolist() == [5]
    # a new episode: counted again from zero, warned again
    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always")
        pol.predict(obs[None, :], episode_start=np.array([True]))
    assert pol.solver_failures.tolist() == [1]
    assert len([w for w in rec if "MPC solve failed" in str(w.message)]) == 1


@pytest.mark.parametrize(
    "gains, field",
    [
        ({"horizon": 0.2}, "NMPCGains.horizon"),
        ({"step": 0.0}, "NMPCGains.step"),
        ({"solver": "snopt"}, "NMPCGains.solver"),
        ({"max_iter": 0}, "NMPCGains.max_iter"),
        ({"observer_gain": 1.5}, "NMPCGains.observer_gain"),
        ({"q_pos": -1.0}, "NMPCGains.q_pos"),
    ],
)
def test_bad_options_name_the_option(gains, field):
    with pytest.raises(ValueError, match=field.replace(".", r"\.")):
        baselines.make_baseline("nmpc", _env(duration=1.0), **gains)


def test_horizon_grid_covers_half_a_second():
    g = nmpc_mod.NMPCGains()
    grid = g.grid(0.02)
    assert grid[0] == 0.02 and sum(grid) >= 0.5


def test_evaluate_runs_nmpc_on_tracking(tmp_path):
    from nh_envs.bench import evaluate

    res = evaluate("nmpc_offset_free", "nh_envs/Tracking-v0", {"duration": 1.0}, episodes=1)
    assert res.episodes[0].status == "ok"


def test_listed_by_nh_envs_list(capsys):
    from nh_envs.bench.cli import main

    assert main(["list"]) == 0
    out = capsys.readouterr().out
    assert "nmpc " in out and "nmpc_offset_free" in out and "unavailable" not in out


def test_without_casadi_listed_unavailable_with_hint(monkeypatch, capsys):
    """Simulated missing CasADi: import of baselines still works, the MPCs are listed as
    unavailable with the install hint, and building one raises an ImportError with it."""
    real = importlib.util.find_spec

    def find_spec(name, *a, **k):
        return None if name == "casadi" else real(name, *a, **k)

    monkeypatch.setattr(importlib.util, "find_spec", find_spec)
    from nh_envs.bench.cli import main

    assert main(["list"]) == 0
    out = capsys.readouterr().out
    line = next(s for s in out.splitlines() if s.strip().startswith("nmpc "))
    assert "unavailable" in line and "pip install 'nh-envs[mpc]'" in line
    with pytest.raises(ImportError, match=r"nh-envs\[mpc\]"):
        baselines.make_baseline("nmpc", _env(duration=1.0))
    assert main(
        ["eval", "--policy", "nmpc", "--env", "nh_envs/Tracking-v0", "--episodes", "1"]
    ) in (0, 1)


def test_reference_extrapolation_is_exact_on_a_circle():
    """Constant v_r, ω_r: the extrapolated reference is the circle (to RK4 accuracy)."""
    s = (1.0, 0.0, math.pi / 2, 0.0)
    out = s
    for _ in range(10):
        out = nmpc_casadi.rk4_substeps(
            nmpc_casadi.reference_derivatives, out, 0.05, 1, 0.5, 0.5, 0.0, 0.0, 0.0, math
        )
    t = 0.5
    np.testing.assert_allclose(out[:2], (math.cos(0.5 * t), math.sin(0.5 * t)), atol=1e-7)
