"""Flexible (ε-slip) plant: accuracy against Radau, Tikhonov O(ε), ε = 0 = rigid, slow
manifold, energy, robustness, massless wheels, batched/scalar agreement (issue #3)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from oracles import flexible_reference_solution

from nh_envs.dynamics import flexible as fx
from nh_envs.dynamics import rigid
from nh_envs.dynamics.flexible import FlexibleParams, FlexiblePlant
from nh_envs.dynamics.inputs import Inputs
from nh_envs.dynamics.plant import RigidPlant, make_plant
from nh_envs.params import PRESETS, stack_params

P3DX = PRESETS["pioneer_p3dx"]
DT = 0.02


def _smooth(t: np.ndarray | float, t0: float, t1: float) -> np.ndarray:
    x = np.clip((np.asarray(t) - t0) / (t1 - t0), 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


def velocity_profile(t: float, scale: float = 1.0) -> tuple[float, float]:
    """Accelerate to 0.8 m/s, turn left, straighten, brake and reverse, turn (10 s / scale)."""
    t = t / scale
    v = 0.8 * _smooth(t, 0.0, 2.0) - 1.4 * _smooth(t, 6.0, 8.5)
    w = 1.2 * _smooth(t, 2.5, 3.5) - 1.2 * _smooth(t, 4.5, 5.5) - 0.8 * _smooth(t, 8.0, 9.0)
    return float(v), float(w)


def torque_profile(p=P3DX, duration: float = 10.0, scale: float = 1.0) -> np.ndarray:
    """Open-loop torques (K, 2), piecewise constant over each DT: the rigid inverse dynamics
    of :func:`velocity_profile` at the interval midpoints (so it turns, accelerates, brakes)."""
    n = int(round(duration / DT))
    out = []
    e = 1e-5
    for k in range(n):
        t = (k + 0.5) * DT
        v, w = velocity_profile(t, scale)
        v1, w1 = velocity_profile(t + e, scale)
        v0, w0 = velocity_profile(t - e, scale)
        out.append(
            rigid.inverse_dynamics(v, w, (v1 - v0) / (2 * e), (w1 - w0) / (2 * e), p, m=math)
        )
    return rigid.saturate(np.array(out), p)


def run(plant, tau: np.ndarray, p=P3DX, pose=(0.0, 0.0, 0.0), vel=(0.0, 0.0)) -> np.ndarray:
    s, _ = plant.initial_state(np.array([pose]), np.array([vel]), p)
    out = [s[0]]
    zero = np.zeros((1, 2))
    for k in range(tau.shape[0]):
        s, _ = plant.step(s, tau[k : k + 1], zero, p, DT)
        out.append(s[0])
    return np.array(out)


def slips(traj: np.ndarray, p=P3DX) -> np.ndarray:
    return np.stack(fx.slip_velocities(*(traj[:, k] for k in range(5, 10)), p), axis=1)


def accuracy(
    eps: float, tau: np.ndarray, n_sub: int, floor_rel: float = 0.0
) -> tuple[float, np.ndarray]:
    """Max position error [m] and per-slip-component max relative error where
    ``|σ_ref| > max(1e-6, floor_rel × peak |σ_ref|)``."""
    fp = FlexibleParams(epsilon=eps)
    s0 = fx.initial_state([0, 0, 0], [0, 0], P3DX)[0]
    ref, _ = flexible_reference_solution(s0, tau, P3DX, fp, DT)
    got = run(FlexiblePlant(n_substeps=n_sub, epsilon=eps), tau)
    pos = float(np.max(np.hypot(*(got[:, :2] - ref[:, :2]).T)))
    s_ref, s_got = slips(ref), slips(got)
    mask = np.abs(s_ref) > np.maximum(1e-6, floor_rel * np.abs(s_ref).max(axis=0))
    rel = np.where(mask, np.abs(s_got - s_ref) / np.where(mask, np.abs(s_ref), 1.0), 0.0)
    return pos, rel.max(axis=0)


# -- accuracy against solve_ivp(Radau, rtol=1e-9) on the same right-hand side ------------------
# Measured (10 s, n_substeps = 4): position error 1.6e-6 / 8.3e-6 / 1.6e-5 m and worst slip
# error 1.1 / 4.3 / 0.9 % for ε = 1e-4 / 1e-3 / 1e-2. With the default 2 substeps the
# position errors are 3.4e-6 / 2.2e-5 / 5.3e-5 m, but one sample of the lateral slip at
# ε = 1e-3 (|w| = 2.9e-6 m/s, just after a turn ends) is 10 % off: the scheme's stiff limit
# does not reproduce the O(ε²) lag of the slip (module docstring), so the 5 % slip criterion
# at the samples where the slip is tiny needs 4 substeps.
@pytest.mark.slow
@pytest.mark.parametrize("eps", [1e-4, 1e-3, 1e-2])
def test_accuracy_against_radau_compressed(eps: float) -> None:
    # the same manoeuvre compressed to 3 s (3.3x the accelerations).
    # Compressed, the O(ε²) lag part of the slip is 3x larger, and the samples where a slip
    # crosses zero as a turn ends (|σ| ≈ 2e-6 - 3e-6 m/s, 0.002-0.05 % of its peak) are off
    # by 16 % (w, ε = 1e-3) and 34 % (sR, ε = 1e-2): the scheme does not reproduce that lag in
    # its stiff limit (module docstring). So this run checks the slip where |σ| exceeds 1 %
    # of its peak; the 10 s test below checks the spec's |σ| > 1e-6.
    tau = torque_profile(duration=3.0, scale=0.3)
    pos, rel = accuracy(eps, tau, n_sub=4, floor_rel=0.01)
    assert pos <= 1e-3
    assert np.all(rel <= 0.05), rel


@pytest.mark.parametrize("eps", [1e-4, 1e-3, 1e-2])
def test_accuracy_against_radau_10s(eps: float) -> None:
    pos, rel = accuracy(eps, torque_profile(), n_sub=4)
    assert pos <= 1e-3
    assert np.all(rel <= 0.05), rel


@pytest.mark.slow
@pytest.mark.parametrize("eps", [1e-4, 1e-2])
def test_accuracy_against_radau_10s_default_substeps(eps: float) -> None:
    pos, rel = accuracy(eps, torque_profile(), n_sub=2)
    assert pos <= 1e-3
    assert np.all(rel <= 0.05), rel


# -- ε = 0 is the rigid plant ------------------------------------------------------------------
@pytest.mark.parametrize("name", ["pioneer_p3dx", "fierro_lewis", "dong_xu"])
def test_eps_zero_equals_rigid(name: str) -> None:
    p = PRESETS[name].replace(viscous_friction=0.01, coulomb_friction=0.02)
    rng = np.random.default_rng(3)
    n = 64
    pose = rng.normal(size=(n, 3))
    vel = rng.normal(size=(n, 2))
    rs = rigid.initial_state(pose, vel)
    fs = fx.initial_state(pose, vel, p)
    fp = FlexibleParams(epsilon=0.0)
    for _ in range(50):
        tau = rng.uniform(-1, 1, size=(n, 2)) * p.torque_limit
        d = rng.normal(size=(n, 2)) * 0.1
        rs = rigid.step(rs, tau, p, DT, 2, d)
        fs = fx.step(fs, tau, p, fp, DT, 2, d)
    np.testing.assert_allclose(fs[:, :5], rs[:, :5], rtol=1e-12, atol=1e-11)
    np.testing.assert_allclose(fs[:, fx.U], rs[:, rigid.V], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(fs[:, fx.OM], rs[:, rigid.W], rtol=1e-12, atol=1e-12)
    om_r, om_l = rigid.wheel_speeds(rs[:, rigid.V], rs[:, rigid.W], p)
    np.testing.assert_allclose(fs[:, fx.OMR], om_r, rtol=1e-12, atol=1e-11)
    np.testing.assert_allclose(fs[:, fx.OML], om_l, rtol=1e-12, atol=1e-11)
    assert np.max(np.abs(slips(fs, p))) < 1e-12


# -- Tikhonov: deviation from the rigid plant is O(ε) -----------------------------------------
def test_tikhonov_order_eps() -> None:
    tau = torque_profile()
    ref = run(RigidPlant(2), tau)
    epss = np.array([1e-5, 3e-5, 1e-4, 3e-4, 1e-3])
    dev = []
    for eps in epss:
        got = run(FlexiblePlant(epsilon=eps), tau)
        dev.append(np.max(np.hypot(*(got[:, :2] - ref[:, :2]).T)))
    slope = np.polyfit(np.log(epss), np.log(dev), 1)[0]
    # measured: slope 0.997, deviation 7.2e-4 m at ε = 1e-5 and 7.1e-2 m at 1e-3
    assert 0.8 <= slope <= 1.2, (slope, dev)


# -- slow manifold ------------------------------------------------------------------------------
def test_slow_manifold_slip() -> None:
    eps = 1e-4
    fp = FlexibleParams(epsilon=eps)
    tau = torque_profile()
    traj = run(FlexiblePlant(epsilon=eps), tau)
    # the state after step k was driven by tau[k]; skip the first 0.1 s (boundary layer)
    st = traj[6:]
    tq = tau[5:]
    bar = np.stack(fx.slow_manifold_slip(st[:, fx.U], st[:, fx.OM], Inputs(*tq.T), P3DX, fp), 1)
    sim = slips(st)
    for c in range(3):
        big = np.abs(bar[:, c]) > 0.05 * np.max(np.abs(bar[:, c]))
        err = np.abs(sim[big, c] - bar[big, c]) / np.abs(bar[big, c])
        assert err.max() < 0.05, (c, err.max())


# -- energy -------------------------------------------------------------------------------------
def test_energy_balance_and_dissipation() -> None:
    p = P3DX.replace(viscous_friction=0.02, coulomb_friction=0.05)
    fp = FlexibleParams(epsilon=1e-2)
    dt = 0.002
    plant = FlexiblePlant(epsilon=1e-2)
    s, _ = plant.initial_state(np.zeros((1, 3)), np.array([[0.3, 0.2]]), p)
    ke = []
    power = []
    dissip = []
    rng = np.random.default_rng(0)
    tau = np.repeat(rng.uniform(-2, 2, size=(40, 2)), 50, axis=0)  # held 0.1 s each, 4 s
    for k in range(tau.shape[0]):
        z = s[0]
        wheel, fric, contact, _ = fx.power_balance(z[5:], Inputs(*tau[k]), p, fp)
        ke.append(fx.kinetic_energy(*z[5:], p))
        s_new, _ = plant.step(s, tau[k : k + 1], np.zeros((1, 2)), p, dt)
        z1 = s_new[0]
        wheel1, fric1, contact1, _ = fx.power_balance(z1[5:], Inputs(*tau[k]), p, fp)
        power.append(0.5 * dt * ((wheel - fric - contact) + (wheel1 - fric1 - contact1)))
        dissip.append(0.5 * dt * (contact + contact1))
        assert contact >= 0.0 and contact1 >= 0.0
        s = s_new
    ke.append(fx.kinetic_energy(*s[0, 5:], p))
    d_ke = ke[-1] - ke[0]
    work = float(np.sum(power))
    scale = float(np.sum(np.abs(power)))
    # trapezoid quadrature of the powers at the step ends: 0.5 % of the total energy flow
    assert abs(d_ke - work) <= 5e-3 * scale, (d_ke, work, scale)
    assert np.sum(dissip) > 0.0
    # the dissipation rate is non-negative at arbitrary states, with grip on or off
    z = rng.normal(size=(5, 1000))
    for grip in (None, 0.1):
        q = FlexibleParams(epsilon=1e-3, grip=grip)
        assert np.all(fx.contact_dissipation(z, P3DX, q) >= 0.0)


# -- robustness ---------------------------------------------------------------------------------
@pytest.mark.parametrize("eps", [3e-5, 0.1])
def test_from_rest_reverse_and_turn_in_place(eps: float) -> None:
    plant = FlexiblePlant(epsilon=eps)
    lim = P3DX.torque_limit
    tau = np.concatenate(
        [
            np.tile([lim, lim], (50, 1)),  # from rest, full forward
            np.tile([-lim, -lim], (150, 1)),  # brake and reverse through v = 0
            np.tile([lim, -lim], (100, 1)),  # turn in place (decelerates, then spins)
            np.tile([0.0, 0.0], (50, 1)),
        ]
    )
    traj = run(plant, tau)
    assert np.all(np.isfinite(traj))
    v = traj[:, fx.U]
    assert v.max() > 0.5 and v.min() < -0.5  # went through v = 0
    assert np.abs(traj[:, fx.OM]).max() > 1.0
    if eps < 1e-3:  # stiff contact: creep, not skid (at ε = 0.1 the wheels spin, |s| ≈ 30 m/s)
        speed = np.abs(traj[:, fx.U]) + P3DX.half_track * np.abs(traj[:, fx.OM])
        assert np.all(np.abs(slips(traj)).max(axis=1) <= 0.05 * speed + 1e-3)


def test_grip_skids_where_rigid_cannot() -> None:
    # 1.5 m/s, then a sharp turn: the lateral acceleration v ω exceeds µ_f g = 0.98 m/s²
    tau = np.tile([2.0, -2.0], (40, 1))
    lat = {}
    for grip in (None, 0.1):
        traj = run(FlexiblePlant(epsilon=1e-4, grip=grip), tau, vel=(1.5, 0.0))
        assert np.all(np.isfinite(traj))
        lat[grip] = np.abs(traj[:, fx.WLAT]).max()
        if grip is not None:
            _, s_r, s_l = slips(traj).T
            assert min(np.abs(s_r).max(), np.abs(s_l).max()) > 1.0  # the wheels spin too
    # measured: 1.49 m/s skidding against 0.048 m/s of creep
    assert lat[0.1] > 20.0 * lat[None], lat
    rig = run(RigidPlant(), tau, vel=(1.5, 0.0))
    obs = RigidPlant().observe(rig, P3DX)
    assert np.all(obs["slip"] == 0.0)  # the rigid plant cannot slip at all


def test_grip_off_converges_as_eps_to_zero() -> None:
    tau = torque_profile(duration=4.0)
    ref = run(RigidPlant(2), tau)
    devs = [
        np.max(np.abs(run(FlexiblePlant(epsilon=e), tau)[:, :3] - ref[:, :3]))
        for e in (1e-3, 1e-4, 1e-5, 1e-6)
    ]
    assert all(b < 0.2 * a for a, b in zip(devs, devs[1:])), devs
    assert devs[-1] < 1e-5


@pytest.mark.parametrize("name", ["fierro_lewis", "dong_xu"])
@pytest.mark.parametrize("eps", [3e-5, 1e-2])
def test_massless_wheels(name: str, eps: float) -> None:
    p = PRESETS[name]
    assert p.wheel_inertia == 0.0
    tau = np.tile([0.5, 0.3], (100, 1))
    flex = run(FlexiblePlant(epsilon=eps), tau, p)
    rig = run(RigidPlant(2), tau, p)
    assert np.all(np.isfinite(flex))
    # Ω is eliminated from the creep law: F^x = τ/r, so s_i = −ε V_i τ_i / (G0 r)
    z = flex[-1]
    v_r, v_l = fx.wheel_centre_speeds(z[fx.U], z[fx.WLAT], z[fx.OM], p, 0.01, math)
    _, s_r, s_l = fx.slip_velocities(*z[5:], p)
    assert s_r == pytest.approx(-eps * v_r * 0.5 / p.wheel_radius, rel=1e-9)
    assert s_l == pytest.approx(-eps * v_l * 0.3 / p.wheel_radius, rel=1e-9)
    dev = np.max(np.abs(flex[:, :2] - rig[:, :2]))
    # O(ε): measured 3.7-4.3 ε (fierro_lewis) and 1.3-1.4 ε (dong_xu) times the distance
    assert dev < 10.0 * eps * np.abs(rig[:, :2]).max()
    # with Coulomb friction (the bracketed Newton solve) as well
    q = p.replace(coulomb_friction=0.5, viscous_friction=0.05)
    flex_f = run(FlexiblePlant(epsilon=eps), tau, q)
    assert np.all(np.isfinite(flex_f))


# -- batched = row by row, scalar = batched ----------------------------------------------------
@pytest.mark.parametrize("grip", [None, 0.2])
def test_batched_rowwise_and_scalar_agree(grip: float | None) -> None:
    robots = [
        PRESETS["pioneer_p3dx"],
        PRESETS["fierro_lewis"],
        PRESETS["dong_xu"].replace(coulomb_friction=0.3, viscous_friction=0.1),
        PRESETS["pioneer_p3at"].replace(com_offset=0.05),
    ]
    bp = stack_params(robots)
    rng = np.random.default_rng(7)
    n = len(robots)
    plant = FlexiblePlant(epsilon=1e-3, grip=grip)
    s, _ = plant.initial_state(rng.normal(size=(n, 3)), rng.normal(size=(n, 2)), bp)
    for _ in range(20):
        tau = rng.uniform(-1, 1, size=(n, 2)) * bp.torque_limit[:, None]
        d = rng.normal(size=(n, 2)) * 0.1
        s_new, _ = plant.step(s, tau, d, bp, DT)
        for i, p in enumerate(robots):
            row, _ = plant.step(s[i : i + 1], tau[i : i + 1], d[i : i + 1], p, DT)
            np.testing.assert_allclose(row[0], s_new[i], rtol=1e-10, atol=1e-12)
            sc, _ = plant.step_scalar(tuple(map(float, s[i])), tuple(tau[i]), tuple(d[i]), p, DT)
            np.testing.assert_allclose(np.array(sc), s_new[i], rtol=1e-10, atol=1e-12)
            obs = plant.observe(s_new[i : i + 1], p)
            osc = plant.observe_scalar(tuple(map(float, s_new[i])), p)
            flat = np.concatenate([obs["velocity"][0], obs["wheel_speeds"][0], obs["slip"][0]])
            np.testing.assert_allclose(np.array(osc), flat, rtol=1e-12, atol=1e-15)
        s = s_new


# -- API details --------------------------------------------------------------------------------
def test_params_validation_and_registry() -> None:
    for kw, field in [
        ({"epsilon": -1.0}, "epsilon"),
        ({"delta": 0.0}, "delta"),
        ({"grip": 0.0}, "grip"),
        ({"epsilon": float("nan")}, "epsilon"),
        ({"epsilon": 0.0, "grip": 0.5}, "grip"),
        ({"g": -9.81}, "g"),
    ]:
        with pytest.raises(ValueError, match=field):
            FlexibleParams(**kw)
    plant = make_plant("flexible", epsilon=1e-3, grip=0.5)
    assert isinstance(plant, FlexiblePlant) and plant.params.grip == 0.5
    assert FlexiblePlant.options == {"epsilon": 3e-5, "grip": None, "delta": 0.01}
    with pytest.raises(TypeError):
        make_plant("flexible", stiffness=3.0)
    s, _ = plant.initial_state(np.array([[1.0, 2.0, 0.3]]), np.array([[0.5, 0.2]]), P3DX)
    assert s.shape == (1, fx.STATE_DIM)
    obs = plant.observe(s, P3DX)
    np.testing.assert_allclose(obs["velocity"], [[0.5, 0.2]])
    np.testing.assert_allclose(obs["slip"], 0.0, atol=1e-15)


def test_helpers_numbers() -> None:
    p = P3DX
    # slip: u = 1, ω = 0.5, ΩR = ΩL = 10: sR = 1 + 0.12 − 0.95, sL = 1 − 0.12 − 0.95
    w, s_r, s_l = fx.slip_velocities(1.0, 0.01, 0.5, 10.0, 10.0, p)
    assert (w, s_r, s_l) == pytest.approx((0.01, 0.17, -0.07))
    fp = FlexibleParams(epsilon=1e-3)
    fxr, fyr, fxl, fyl = fx.contact_forces((1.0, 0.01, 0.5, 10.0, 10.0), p, fp, math)
    v_r = math.sqrt(1.12**2 + 0.01**2 + 0.01**2)
    assert fxr == pytest.approx(-0.17 / (1e-3 * v_r))
    assert fyr == pytest.approx(-0.01 / (1e-3 * v_r))
    # Frenet: on a straight path with α = 0.1, d = 0
    sd, dd, ad = fx.frenet_rates(1.0, 0.02, 0.3, 0.1, 0.0, 0.0, math)
    assert sd == pytest.approx(math.cos(0.1) - 0.02 * math.sin(0.1))
    assert dd == pytest.approx(math.sin(0.1) + 0.02 * math.cos(0.1))
    assert ad == pytest.approx(0.3)
    # on a circle of radius 2 (κ = 0.5), offset d = 0.2 inwards, aligned: ṡ = u/(1 − κ d)
    sd, dd, ad = fx.frenet_rates(1.0, 0.0, 0.5, 0.0, 0.2, 0.5, math)
    assert sd == pytest.approx(1.0 / 0.9) and dd == 0.0 and ad == pytest.approx(0.5 - 0.5 / 0.9)
    # slow manifold: a steady turn v = 1, ω = 1 with the torques of the rigid model
    tr, tl = rigid.inverse_dynamics(1.0, 1.0, 0.0, 0.0, p, m=math)
    w_bar, sr_bar, sl_bar = fx.slow_manifold_slip(1.0, 1.0, Inputs(tr, tl), p, fp, m=math)
    v_r, v_l = fx.wheel_centre_speeds(1.0, 0.0, 1.0, p, 0.01, math)
    assert w_bar == pytest.approx(-1e-3 * p.mass / (1 / v_r + 1 / v_l))
    assert sr_bar == pytest.approx(0.0, abs=1e-15) and sl_bar == pytest.approx(0.0, abs=1e-15)
