"""The claims of Dong & Xu (2001), Lang (2013, EKF) and LAJD (2021, slip) as tests.

Each paper claim is a test on its preset (``nh_envs/registration.py``); measured values are written
next to the asserted bounds. Slip (LAJD (2021)) at the paper's ε = 3e-5 changes the path deviation
by 0.05 mm (``docs/models.md``, "Flexible model"), so the claims "slip-aware beats its ε = 0 twin"
and "deviation grows with speed" are tested at ε = 1e-2, where slip is visible; the ε = 3e-5 result
is recorded as what it is (no lateral advantage; the compensation reproduces the rigid-plant run and
cuts the speed error 10x).
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import baselines
import nh_envs  # noqa: F401  (registers the ids)
from baselines.dong_xu import (
    DongXuGains,
    chained_dynamics,
    chained_inputs,
    chained_state,
    input_matrix_inverse,
    regressor,
)
from baselines.estimation import EKFNoise, OdometryEKF, ekf_motion
from baselines.slip_frenet import lookahead_coordinates, lookahead_frenet_rates
from baselines.wheel_pi import WheelPIGains, pi_gains, pi_step
from nh_envs.dynamics.inputs import Inputs
from nh_envs.dynamics.rigid import accelerations
from nh_envs.params import get_robot
from nh_envs.sim.tasks import wrap_angle


def _ix(env):
    return {n: i for i, n in enumerate(env.unwrapped.observation_names)}


# -- Dong & Xu (2001) --------------------------------------------------------------------------
def test_chained_form_dynamics_match_the_rigid_plant():
    """M2 u̇ + C2 u = B2 τ on the rigid plant's accelerations; Y2 a = M2 ξ̇ + C2 ξ; B2⁻¹."""
    rng = np.random.default_rng(0)
    p = get_robot("dong_xu").replace(mass=1.7, inertia=0.6)
    n = 50
    x, y, th = rng.normal(size=(3, n)) * 2
    v, w = rng.normal(size=(2, n))
    tau_r, tau_l = rng.normal(size=(2, n)) * 5
    vd, wd = accelerations(v, w, Inputs(tau_r, tau_l), p, np)
    _, x2, x3 = chained_state(x, y, th)
    u1, u2 = chained_inputs(v, w, x2)
    dx2 = u1 * x3
    # u̇ from ν̇: u1 = ω, u2 = v − ω x2 -> u̇2 = v̇ − ω̇ x2 − ω ẋ2
    du1, du2 = wd, vd - wd * x2 - w * dx2
    a = np.tile([p.mass, p.inertia], (n, 1))
    (m11, m12, m21, m22), (c11, c21) = chained_dynamics(x2, dx2, a)
    lhs1 = m11 * du1 + m12 * du2 + c11 * u1
    lhs2 = m21 * du1 + m22 * du2 + c21 * u1
    # B2 τ = (1/R) [[x2 + L, x2 − L], [1, 1]] τ
    r_, half = p.wheel_radius, p.half_track
    np.testing.assert_allclose(lhs1, ((x2 + half) * tau_r + (x2 - half) * tau_l) / r_, atol=1e-9)
    np.testing.assert_allclose(lhs2, (tau_r + tau_l) / r_, atol=1e-9)
    y11, y12, y21 = regressor(x2, dx2, u1, u2, du1, du2)
    np.testing.assert_allclose(y11 * p.mass + y12 * p.inertia, lhs1, atol=1e-9)
    np.testing.assert_allclose(y21 * p.mass, lhs2, atol=1e-9)
    t_r, t_l = input_matrix_inverse(x2, r_, half, lhs1, lhs2)
    np.testing.assert_allclose(np.stack([t_r, t_l]), np.stack([tau_r, tau_l]), atol=1e-9)


def _run_dong_xu(env, policy, record=False):
    obs, info = env.reset(seed=0)
    ix = _ix(env)
    a_max, steps = 0.0, 0
    while True:
        action, _ = policy.predict(obs)
        obs, _, term, trunc, info = env.step(action)
        steps += 1
        a_max = max(a_max, float(np.abs(policy._state["a_hat"]).max()))
        if term or trunc:
            break
    o = obs.astype(float)
    th, thr = o[ix["theta"]], o[ix["ref_theta"]]
    v, w, vr, wr = o[ix["v"]], o[ix["omega"]], o[ix["ref_v"]], o[ix["ref_omega"]]
    q_dot_err = math.sqrt(
        (v * math.cos(th) - vr * math.cos(thr)) ** 2
        + (v * math.sin(th) - vr * math.sin(thr)) ** 2
        + (w - wr) ** 2
    )
    return {
        "time": env.unwrapped.time,
        "terminated": term,
        "position": info["position_error"],
        "heading": abs(float(wrap_angle(th - thr, math))),
        "velocity": q_dot_err,
        "a_max": a_max,
        "p": float(policy._state["p"][0]),
    }


def test_dong_xu_paper_case_converges_at_dt_0001():
    """Dong & Xu (2001), §IV with its gains (Γ = I, â(0) = (0.5, 0.5)) at dt = 0.001: q − q_d → 0,
    q̇ − q̇_d → 0, p → 0, â bounded. Measured at t = 20 s: position 1.4e-8 m, heading 8.6e-9 rad,
    max |â| 1.99, |p| 3e-9 (float32 observations limit the floor)."""
    env = gym.make("nh_envs/DongXu2001-v0", observation="measurement")
    pol = baselines.make_baseline("dong_xu_adaptive", env, preset="paper")
    assert pol.gains == DongXuGains.preset("paper")
    assert pol.gains.gamma == (1.0, 1.0) and pol.gains.a0 == (0.5, 0.5)
    res = _run_dong_xu(env, pol)
    assert res["time"] == pytest.approx(20.0) and not res["terminated"]
    assert res["position"] < 1e-3 and res["heading"] < 1e-3 and res["velocity"] < 1e-3, res
    assert res["a_max"] < 10.0, res  # bounded (it need not converge to a = (1, 1))
    assert abs(res["p"]) < 1e-6, res


def test_dong_xu_safe_defaults_converge_at_dt_002():
    """Default (discrete-time-safe) gains, true (m, I) = (2, 0.5) vs nominal (1, 1), circle
    r = 1.5 at ω = 0.8, dt = 0.02: measured at 40 s position 2.9e-8 m, heading 4.2e-8 rad."""
    env = gym.make(
        "nh_envs/Tracking-v0",
        robot="dong_xu",
        mismatch={"mass": 2.0, "inertia": 0.5},
        reference="circle",
        radius=1.5,
        speed=1.2,
        dt=0.02,
        duration=40.0,
        observation="measurement",
    )
    pol = baselines.make_baseline("dong_xu_adaptive", env)
    assert pol.gains.gamma == (100.0, 100.0) and pol.gains.projection
    res = _run_dong_xu(env, pol)
    assert res["time"] == pytest.approx(40.0) and not res["terminated"]
    assert res["position"] < 1e-3 and res["heading"] < 1e-3 and res["velocity"] < 1e-3, res
    assert res["a_max"] < 10.0, res


def test_dong_xu_paper_gains_diverge_at_dt_002_safe_gains_do_not():
    """The documented deviation (``docs/controllers.md`` §4): the paper case at dt = 0.02 diverges
    with Γ = I (measured: |â| ≈ 5e3 and 2.2 m error at 3 s) and converges with the safe
    Γ = 100 I."""
    kw = {"observation": "measurement", "dt": 0.02}
    env = gym.make("nh_envs/DongXu2001-v0", **kw, duration=3.0)
    res = _run_dong_xu(env, baselines.make_baseline("dong_xu_adaptive", env, preset="paper"))
    assert res["a_max"] > 100.0 or res["position"] > 1.0 or res["terminated"], res
    env = gym.make("nh_envs/DongXu2001-v0", **kw)
    safe = baselines.make_baseline("dong_xu_adaptive", env, a0=(0.5, 0.5))
    res = _run_dong_xu(env, safe)
    assert res["position"] < 1e-3 and res["heading"] < 1e-3 and res["velocity"] < 1e-3, res


def test_dong_xu_gains_validation():
    with pytest.raises(ValueError, match="gamma"):
        DongXuGains(gamma=(1.0, -1.0))
    with pytest.raises(ValueError, match="unknown DongXuGains preset 'nope'"):
        DongXuGains.preset("nope")
    env = gym.make("nh_envs/DongXu2001-v0", observation="measurement")
    pol = baselines.make_baseline("dong_xu_adaptive", env, preset="paper", gamma=(3.0, 3.0))
    assert pol.gains.gamma == (3.0, 3.0) and pol.gains.a0 == (0.5, 0.5)


# -- Lang (2013): EKF calibration --------------------------------------------------------------
def test_ekf_jacobians_match_finite_differences():
    rng = np.random.default_rng(1)
    n, h = 8, 0.05
    x = np.column_stack(
        [rng.normal(size=(n, 3)), rng.uniform(0.05, 0.2, n), rng.uniform(0.1, 0.4, n)]
    )
    om = rng.normal(size=(n, 2)) * 5
    _, f, g = ekf_motion(x, om[:, 0], om[:, 1], h)
    eps = 1e-6
    for j in range(5):
        dx = np.zeros(5)
        dx[j] = eps
        fp_, _, _ = ekf_motion(x + dx, om[:, 0], om[:, 1], h)
        fm, _, _ = ekf_motion(x - dx, om[:, 0], om[:, 1], h)
        np.testing.assert_allclose(f[:, :, j], (fp_ - fm) / (2 * eps), atol=1e-7)
    for j in range(2):
        d = np.zeros(2)
        d[j] = eps
        fp_, _, _ = ekf_motion(x, om[:, 0] + d[0], om[:, 1] + d[1], h)
        fm, _, _ = ekf_motion(x, om[:, 0] - d[0], om[:, 1] - d[1], h)
        np.testing.assert_allclose(g[:, :, j], (fp_ - fm) / (2 * eps), atol=1e-7)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_ekf_converges_within_one_percent_under_lang_excitation(seed):
    """Lang (2013): wheel speeds (4, 2) rad/s (open loop through a wheel PI loop) on the Lang preset
    (truth r × 0.9, b × 1.1, noisy pose and encoders). The estimates start at the nominal
    geometry (11 % and 9 % off) and stay within 1 % of the truth from t = 2 s to 10 s (measured
    at seed 0: |r̂/r − 1| ≤ 6e-4, |b̂/b − 1| ≤ 2.3e-3 after 2 s)."""
    env = gym.make("nh_envs/Lang2013EKF-v0", observation="measurement", duration=10.0)
    obs, _ = env.reset(seed=seed)
    u = env.unwrapped
    nom, true = u.nominal_robot, u.true_robot
    ix = _ix(env)
    kp, ki = pi_gains(WheelPIGains(), nom)
    ekf = OdometryEKF(nom.wheel_radius, nom.half_track, u.config.dt, EKFNoise())
    integ = np.zeros((1, 2))
    worst = 0.0
    for k in range(500):
        o = obs.astype(float)
        est = ekf.step(
            o[[ix["x"], ix["y"], ix["theta"]]], o[ix["wheel_speed_R"]], o[ix["wheel_speed_L"]]
        )
        if k * u.config.dt >= 2.0:
            rel = max(abs(est[0, 3] / true.wheel_radius - 1), abs(est[0, 4] / true.half_track - 1))
            worst = max(worst, rel)
        err = np.array([[4.0 - o[ix["wheel_speed_R"]], 2.0 - o[ix["wheel_speed_L"]]]])
        tau, integ = pi_step(err, integ, kp, ki, u.config.dt, nom.torque_limit)
        obs, *_ = env.step(tau[0] / nom.torque_limit)
    assert worst < 0.01, f"worst relative error after 2 s: {worst:.3g}"


def _track(env, name, seed=0, **gains):
    obs, _ = env.reset(seed=seed)
    pol = baselines.make_baseline(name, env, **gains)
    errs = []
    while True:
        a, _ = pol.predict(obs)
        obs, _, term, trunc, info = env.step(a)
        errs.append(info["position_error"])
        if term or trunc:
            break
    return np.array(errs), pol


def test_ekf_kanayama_beats_kinematic_pi_with_wrong_geometry():
    """Lang preset (nominal r, b off by 10 %): mean position error over the second half (15-30 s)
    measured 65 mm for kinematic_pi (the wrong geometry leaves a steady-state error) and 1.9 mm
    for ekf_kanayama, whose final estimates are within 0.1 % of the truth."""
    env = gym.make("nh_envs/Lang2013EKF-v0", observation="measurement")
    e_pi, _ = _track(env, "kinematic_pi")
    e_ekf, pol = _track(env, "ekf_kanayama")
    half = len(e_pi) // 2
    ss_pi, ss_ekf = e_pi[half:].mean(), e_ekf[half:].mean()
    assert len(e_pi) == len(e_ekf) == 1500
    assert ss_pi > 0.03, ss_pi
    assert ss_ekf < 5e-3 and ss_ekf < ss_pi / 10, (ss_ekf, ss_pi)
    true = env.unwrapped.true_robot
    r_hat, b_hat = pol.estimates()[0]
    assert abs(r_hat / true.wheel_radius - 1) < 0.01 and abs(b_hat / true.half_track - 1) < 0.01


def test_ekf_kanayama_open_loop_excitation_phase():
    """``excitation_time``: wheel speeds driven to (4, 2) rad/s open loop, then tracking."""
    env = gym.make("nh_envs/Lang2013EKF-v0", observation="measurement", duration=3.0)
    obs, _ = env.reset(seed=0)
    ix = _ix(env)
    pol = baselines.make_baseline("ekf_kanayama", env, excitation_time=2.0)
    speeds = []
    for _ in range(150):
        a, _ = pol.predict(obs)
        obs, *_ = env.step(a)
        speeds.append((obs[ix["time"]], obs[ix["wheel_speed_R"]], obs[ix["wheel_speed_L"]]))
    s = np.array(speeds)
    during = s[(s[:, 0] > 1.0) & (s[:, 0] < 2.0)]
    np.testing.assert_allclose(during[:, 1:], np.tile([4.0, 2.0], (len(during), 1)), atol=0.1)
    with pytest.raises(ValueError, match="excitation_time"):
        baselines.make_baseline("ekf_kanayama", env, excitation_time=-1.0)


# -- LAJD (2021): slip-aware Serret–Frenet -----------------------------------------------------
def _lookahead_truth(env, s_guess):
    u = env.unwrapped
    x, y, th = u.state[:3]
    l = u.nominal_robot.lookahead
    return u.task.path.project(x + l * math.cos(th), y + l * math.sin(th), s_guess), th


def test_lookahead_coordinates_exact_on_a_circle_and_close_on_the_preset_path():
    from nh_envs.references import make_path

    rng = np.random.default_rng(2)
    for name, kw, tol in (
        ("circle", {"radius": 1.3}, 1e-9),
        ("figure_eight", {"scale": 2.5}, 2e-4),
    ):
        path = make_path(name, **kw)
        for _ in range(40):
            s0 = rng.uniform(0, path.length)
            q = path.sample_s(s0)
            d, th = rng.uniform(-0.1, 0.1), q.theta + rng.uniform(-0.3, 0.3)
            x, y = q.x - d * math.sin(q.theta), q.y + d * math.cos(q.theta)
            p0 = path.project(x, y, s0)
            ds, d_p, a_p, _ = lookahead_coordinates(
                p0.d, wrap_angle(th - p0.theta, math), p0.kappa, p0.dkappa_ds, 0.2
            )
            exact = path.project(x + 0.2 * math.cos(th), y + 0.2 * math.sin(th), p0.s + 0.2)
            assert abs(d_p - exact.d) < tol, (name, d_p, exact.d)
            assert abs(p0.s + ds - exact.s) < max(tol, 1e-9) * 10
            assert abs(wrap_angle(a_p - (th - exact.theta), math)) < tol * 10


def test_lookahead_frenet_rates_match_finite_differences():
    """ṡ_p, ḋ_p, α̇_p of the look-ahead point (slip included: ε = 1e-2) against central finite
    differences of the exact projection along a closed-loop run at dt = 0.005 s."""
    env = gym.make(
        "nh_envs/SlipLemniscate2021-v0",
        observation="measurement",
        epsilon=1e-2,
        dt=0.005,
        duration=6.0,
    )
    obs, _ = env.reset(seed=0)
    pol = baselines.make_baseline("slip_frenet", env, epsilon=1e-2)
    l = env.unwrapped.nominal_robot.lookahead
    rows, s_guess = [], None
    for _ in range(1200):
        a, _ = pol.predict(obs)
        obs, *_ = env.step(a)
        pr, th = _lookahead_truth(env, s_guess)
        s_guess = pr.s
        st = env.unwrapped.state
        rows.append((pr.s, pr.d, wrap_angle(th - pr.theta, math), pr.kappa, st[5], st[6], st[7]))
    r = np.array(rows)
    h = 0.005
    fd = (r[2:, :3] - r[:-2, :3]) / (2 * h)
    fd[:, 2] = wrap_angle(r[2:, 2] - r[:-2, 2]) / (2 * h)
    m = r[1:-1]
    sd, dd, ad = lookahead_frenet_rates(m[:, 4], m[:, 5], m[:, 6], m[:, 2], m[:, 1], m[:, 3], l)
    assert np.abs(m[:, 5]).max() > 1e-3  # lateral slip is present
    np.testing.assert_allclose(sd, fd[:, 0], atol=2e-3)
    np.testing.assert_allclose(dd, fd[:, 1], atol=2e-3)
    np.testing.assert_allclose(ad, fd[:, 2], atol=5e-3)


def _follow(env, epsilon, t_from):
    obs, _ = env.reset(seed=0)
    pol = baselines.make_baseline("slip_frenet", env, epsilon=epsilon)
    ix = _ix(env)
    dev, dv, s_guess = [], [], None
    while True:
        a, _ = pol.predict(obs)
        obs, _, term, trunc, info = env.step(a)
        pr, _ = _lookahead_truth(env, s_guess)
        s_guess = pr.s
        if obs[ix["time"]] >= t_from:
            dev.append(abs(pr.d))
            dv.append(abs(obs[ix["v"]] - obs[ix["ref_v"]]))
        if term or trunc:
            assert trunc and not term
            break
    return float(np.mean(dev)), float(np.mean(dv))


def test_slip_frenet_beats_its_rigid_twin_where_slip_is_visible():
    """SlipLemniscate2021-v0 at ε = 1e-2 (plant and controller), rising v* 0.2 → 1 m/s; mean
    look-ahead deviation |d_p| over 7.5-30 s measured 1.08 mm (slip-aware) vs 17.6 mm (ε = 0
    twin), mean speed error 3.3e-4 vs 1.4e-2 m/s (at ε = 1e-3: 0.25 vs 1.6 mm)."""
    env = gym.make("nh_envs/SlipLemniscate2021-v0", observation="measurement", epsilon=1e-2)
    d_aware, v_aware = _follow(env, 1e-2, 7.5)
    d_twin, v_twin = _follow(env, 0.0, 7.5)
    assert d_aware < d_twin / 5, (d_aware, d_twin)
    assert v_aware < v_twin / 10, (v_aware, v_twin)


def test_slip_frenet_at_the_papers_epsilon():
    """At LAJD (2021)'s ε = 3e-5 slip changes the deviation by only 0.05 mm: measured mean |d_p|
    0.2546 mm slip-aware, 0.2093 mm for the twin (slip happens to offset part of the twin's own
    error), and 0.2547 mm for the twin on the *rigid* plant. So the claim "slip-aware is better" is
    not visible laterally at the paper's ε; what is visible is that the compensation is exact: on
    the flexible plant the slip-aware controller reproduces the rigid-plant run (relative difference
    < 1e-3), and its speed error is 10x smaller (4.7e-6 vs 5.0e-5 m/s)."""
    env = gym.make("nh_envs/SlipLemniscate2021-v0", observation="measurement")
    assert env.unwrapped.plant.params.epsilon == 3e-5
    d_aware, v_aware = _follow(env, 3e-5, 7.5)
    d_twin, v_twin = _follow(env, 0.0, 7.5)
    rigid = gym.make(
        "nh_envs/SlipLemniscate2021-v0", observation="measurement", plant="rigid", epsilon=None
    )
    d_rigid, _ = _follow(rigid, 0.0, 7.5)
    assert abs(d_aware / d_rigid - 1) < 1e-3, (d_aware, d_rigid)
    assert abs(d_twin - d_aware) < 1e-4 and d_aware < 1e-3, (d_twin, d_aware)
    assert v_aware < v_twin / 5, (v_aware, v_twin)


def test_slip_frenet_deviation_grows_with_speed():
    """LAJD (2021), §4.2: deviations grow with v*. ε = 1e-2, constant v* ∈ {0.3, 0.6, 0.9} m/s, mean
    |d_p| over 10-25 s. Measured: slip-aware 0.087, 0.44, 2.2 mm; ε = 0 twin 1.4, 12.6, 34 mm."""
    aware, twin = [], []
    for v in (0.3, 0.6, 0.9):
        env = gym.make(
            "nh_envs/SlipLemniscate2021-v0",
            observation="measurement",
            epsilon=1e-2,
            path_speed=v,
            duration=25.0,
        )
        aware.append(_follow(env, 1e-2, 10.0)[0])
        twin.append(_follow(env, 0.0, 10.0)[0])
    assert aware[0] < aware[1] < aware[2], aware
    assert twin[0] < twin[1] < twin[2], twin
    assert all(a < t / 5 for a, t in zip(aware, twin)), (aware, twin)


def test_epsilon_sweep_through_kwargs():
    for env_id, kw in (
        ("nh_envs/SlipLemniscate2021-v0", {"epsilon": 1e-3}),
        ("nh_envs/DongXu2001-v0", {"plant": "flexible", "epsilon": 1e-3}),
        ("nh_envs/Lang2013EKF-v0", {"plant": "flexible", "epsilon": 1e-3}),
    ):
        env = gym.make(env_id, observation="measurement", **kw)
        assert env.unwrapped.plant.params.epsilon == 1e-3
        env.reset(seed=0)
        env.step(np.zeros(2, dtype=np.float32))


def test_slip_frenet_needs_a_lookahead():
    env = gym.make("nh_envs/PathFollowing-v0", observation="measurement")
    with pytest.raises(ValueError, match="lookahead > 0"):
        baselines.make_baseline(
            "slip_frenet", env, nominal=env.unwrapped.nominal_robot.replace(lookahead=0.0)
        )
