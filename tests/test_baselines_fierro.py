"""The claims of Fierro & Lewis (1997) and of the Kanayama law (Lang (2013)) as tests.

Experiments (``docs/controllers.md``, "Experiments from the papers"; presets in
``nh_envs/registration.py``): ``fierro_line`` (§5.3), ``fierro_vertical`` (§5.1),
``fierro_parking`` (§5.2), plus the linearisation of the Kanayama closed loop (Lang (2013)) and
unit checks of the closed forms (ν̇_c, the NN weight rates) against independent computations.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import baselines
import nh_envs  # noqa: F401  (registers the ids)
from baselines.kanayama import (
    KanayamaGains,
    error_rates,
    velocity_command,
    velocity_command_rate,
)
from baselines.nn_backstepping import NNGains, nn_forward, nn_weight_rates
from baselines.wheel_pi import pi_step
from nh_envs.dynamics.inputs import Inputs
from nh_envs.dynamics.rigid import (
    generalized_force,
    shaft_friction,
    wheel_space_inertia,
    wheel_speeds,
    wheel_torques,
)
from nh_envs.params import get_robot


def rollout(env_id: str, name: str, **gains) -> dict[str, np.ndarray]:
    """One episode of baseline ``name`` on ``env_id`` (measurement observation, seed 0)."""
    env = gym.make(env_id, observation="measurement")
    policy = baselines.make_baseline(name, env, **gains)
    obs, info = env.reset(seed=0)
    err, head, v = [], [], []
    done = False
    while not done:
        action, _ = policy.predict(obs)
        obs, _, term, trunc, info = env.step(action)
        assert not term, f"{name} terminated early on {env_id}"
        err.append(info["position_error"])
        head.append(abs(info["heading_error"]))
        v.append(info["measurement"]["velocity"][0])
        done = trunc
    env.close()
    return {"err": np.array(err), "head": np.array(head), "v": np.array(v)}


def _rms_last_quarter(e: np.ndarray) -> float:
    k = len(e) // 4
    return float(np.sqrt(np.mean(e[-k:] ** 2)))


LINE = "nh_envs/FierroLewis1997Line-v0"


@pytest.fixture(scope="module")
def line_errors() -> dict[str, float]:
    return {
        name: _rms_last_quarter(rollout(LINE, name)["err"])
        for name in ("kinematic_pvt", "backstepping", "nn_backstepping")
    }


def test_fierro_line_ordering(line_errors):
    """Fierro & Lewis (1997), §5.3: pvt worst, backstepping keeps a steady-state error, NN
    reduces it.

    RMS position error over the last 25 % (15-20 s) of the ``FierroLewis1997Line-v0`` run,
    measured: kinematic_pvt 3.11 m, backstepping 4.80 mm, nn_backstepping 1.09 mm
    (``docs/controllers.md``'s reference run: ≈ 3.1 m, ≈ 4.8 mm, ≈ 1.3 mm). Margins: pvt > 1 m,
    backstepping within 10 % of the analytic F_v/(M̄₁₁ k4 k1) (next test), NN at least 2.5×
    below backstepping (measured 4.4×) and below 2 mm.
    """
    pvt, bs, nn = (line_errors[k] for k in ("kinematic_pvt", "backstepping", "nn_backstepping"))
    assert pvt > 1.0, line_errors
    assert pvt > bs > nn, line_errors
    assert nn < bs / 2.5, line_errors
    assert nn < 2e-3, line_errors


def test_backstepping_steady_state_error_is_the_friction_offset(line_errors):
    """The nominal model has no friction: in steady state ``e_c = F_v/(M̄₁₁ k4)`` and
    ``e1 = F_v/(M̄₁₁ k4 k1)`` with ``F_v = (τ_f,R + τ_f,L)/r`` at ``Ω = v_r/r`` (4.8 mm here);
    measured 4.80 mm, asserted within 10 % (the disturbance ripples around it)."""
    env = gym.make(LINE)
    robot = env.unwrapped.true_robot
    vr = 0.5
    om_r, om_l = wheel_speeds(vr, 0.0, robot)
    f_v = float(shaft_friction(om_r, robot) + shaft_friction(om_l, robot)) / robot.wheel_radius
    g = baselines.BASELINES["backstepping"].Gains()
    expected = f_v / (robot.mass_eff * g.k4 * g.k1)
    assert expected == pytest.approx(4.8e-3, rel=1e-3)
    assert line_errors["backstepping"] == pytest.approx(expected, rel=0.10)


def test_oracle_backstepping_removes_the_steady_state_error():
    """Fierro & Lewis (1997), §5.3: backstepping "requires exact knowledge of the dynamics to work
    properly". With ``oracle=True`` (true friction known) the last-25 % RMS error drops from 4.8 mm
    to 0.32 mm (measured; only the unknown disturbance is left): asserted < 1 mm."""
    oracle = _rms_last_quarter(rollout(LINE, "backstepping", oracle=True)["err"])
    assert oracle < 1e-3


def test_nn_weights_stay_bounded():
    """Fierro & Lewis (1997), §4.3 (with their ref. 24): the e-modification keeps the weight
    estimates bounded (UUB). On the line with friction and disturbance ‖Ẑ‖_F measured: peak 37.7,
    final 11.4; asserted: peak < 60 and finite."""
    env = gym.make(LINE, observation="measurement")
    policy = baselines.make_baseline("nn_backstepping", env)
    obs, _ = env.reset(seed=0)
    norms, done = [], False
    while not done:
        action, _ = policy.predict(obs)
        obs, _, term, trunc, _ = env.step(action)
        st = policy._state
        norms.append(float(np.sqrt((st["W"] ** 2).sum() + (st["V"] ** 2).sum())))
        done = term or trunc
    assert np.all(np.isfinite(norms))
    assert max(norms) < 60.0


def test_fierro_vertical_backstepping_converges_with_manoeuvres():
    """Fierro & Lewis (1997), §5.1: from (2, 2, 0) to x = 1, y = 0.5 t, θ_r = 90°. Measured: final
    position error 4e-8 m, heading error 9e-9 rad, inside 1 cm after ≈ 5.6 s, and the speed changes
    sign (forward and backward motion). Asserted: inside 1 cm from 8 s on, final < 1e-4 m and
    < 1e-3 rad, both signs of v."""
    run = rollout("nh_envs/FierroLewis1997Vertical-v0", "backstepping")
    assert run["err"][int(8.0 / 0.02) :].max() < 0.01
    assert run["err"][-1] < 1e-4
    assert run["head"][-1] < 1e-3
    assert run["v"].min() < -0.1 and run["v"].max() > 0.1


@pytest.mark.parametrize(
    ("variant", "measured"), [("nn", "1.5 cm / 2.2°"), ("backstepping", "3.0 cm / 3.1°")]
)
def test_fierro_parking_settles_in_a_small_ball(variant, measured):
    """Fierro & Lewis (1997), §5.2: practical stabilization at the target from (−1, 1, 0), with
    forward and backward manoeuvres. Ball: 5 cm and 5° (``docs/controllers.md``), held over the last
    5 s of 20 s. Measured at the end: NN 1.5 cm / 2.2°, backstepping 3.0 cm / 3.1°
    (``docs/controllers.md``: ≈ 3 cm / 3° for backstepping); both inside the ball from ≈ 10 s on
    (asserted from 12 s on)."""
    run = rollout("nh_envs/FierroLewis1997Parking-v0", "fierro_stabilization", variant=variant)
    settled = slice(int(12.0 / 0.02), None)
    assert run["err"][settled].max() < 0.05, measured
    assert np.degrees(run["head"][settled].max()) < 5.0, measured
    last = slice(-int(5.0 / 0.02), None)
    assert run["err"][last].max() < 0.05, measured
    assert np.degrees(run["head"][last].max()) < 5.0, measured
    assert run["v"].min() < -0.05 and run["v"].max() > 0.05


def test_parking_switched_excitation_stays_outside_a_small_ball():
    """Fierro & Lewis (1997), eq. (54) (``g = sin t`` while ``‖e‖ ≥ ε1``) as extracted: with
    ε1 = 0.02 the unit excitation keeps the cart swinging and the robot never enters the 5 cm ball
    (measured: 0.3-0.75 m in the last 5 s). This is why the baseline's default is eq. (42)."""
    run = rollout(
        "nh_envs/FierroLewis1997Parking-v0", "fierro_stabilization", g_function="switched"
    )
    assert run["err"][-int(5.0 / 0.02) :].min() > 0.05


@pytest.mark.parametrize(
    ("vr", "wr", "k"),
    [(0.5, 0.0, (10.0, 5.0, 4.0)), (0.3, 0.4, (10.0, 5.0, 4.0)), (1.2, -0.7, (2.0, 8.0, 1.5))],
)
def test_kanayama_linearisation(vr, wr, k):
    """Lang (2013): the numerical Jacobian at e = 0 of ė(e) with ν = ν_c(e) (Fierro & Lewis (1997),
    eqs. (20)-(21)) has the roots of
    s³ + (k1 + k3 vr) s² + (k1 k3 vr + k2 vr² + ωr²) s + (k1 k2 vr² + k3 vr ωr²)."""
    g = KanayamaGains(*k)

    def closed_loop(e: np.ndarray) -> np.ndarray:
        vc, wc = velocity_command(e[0], e[1], e[2], vr, wr, g, np)
        return np.array(error_rates(e[0], e[1], e[2], vc, wc, vr, wr, np))

    h = 1e-6
    jac = np.column_stack([(closed_loop(h * d) - closed_loop(-h * d)) / (2 * h) for d in np.eye(3)])
    k1, k2, k3 = k
    poly = [1.0, k1 + k3 * vr, k1 * k3 * vr + k2 * vr**2 + wr**2, k1 * k2 * vr**2 + k3 * vr * wr**2]
    got = np.sort_complex(np.linalg.eigvals(jac))
    want = np.sort_complex(np.roots(poly))
    np.testing.assert_allclose(got, want, atol=1e-6)
    assert np.all(got.real < 0)  # Routh-Hurwitz (Lang (2013))


def test_velocity_command_rate_is_the_time_derivative():
    """Fierro & Lewis (1997), eq. (22): the closed-form ν̇_c equals the central difference of ν_c
    along the error dynamics (eq. (20)) and the reference's rates."""
    rng = np.random.default_rng(0)
    g = KanayamaGains()
    for _ in range(20):
        e = rng.uniform(-1, 1, 3)
        v, w, vr, wr, dvr, dwr = rng.uniform(-1, 1, 6)
        de = np.array(error_rates(*e, v, w, vr, wr, np))
        h = 1e-6

        def nu_c(s: float, e=e, de=de, vr=vr, wr=wr, dvr=dvr, dwr=dwr) -> np.ndarray:
            ee = e + s * de
            return np.array(velocity_command(*ee, vr + s * dvr, wr + s * dwr, g, np))

        fd = (nu_c(h) - nu_c(-h)) / (2 * h)
        closed = np.array(velocity_command_rate(*e, v, w, vr, wr, dvr, dwr, g, np))
        np.testing.assert_allclose(closed, fd, rtol=1e-6, atol=1e-7)


def test_scalar_and_batched_paths_agree():
    """One row runs the laws on floats with ``math``; many rows on arrays with ``numpy``: the
    torques are the same."""
    env = gym.make(LINE, observation="measurement")
    obs, _ = env.reset(seed=0)
    rows = [obs]
    for _ in range(30):
        obs, *_ = env.step(np.array([0.3, 0.1], dtype=np.float32))
        rows.append(obs)
    batch = np.asarray(rows)
    for name in ("kinematic_pvt", "kinematic_pi", "backstepping", "nn_backstepping"):
        single = [baselines.make_baseline(name, env) for _ in rows]  # fresh state per row
        one = np.array([p.predict(r)[0] for p, r in zip(single, rows)])
        batched = baselines.make_baseline(name, env)
        batched.predict(batch)  # builds the per-env state of len(rows) envs
        batched.reset()
        if "V" in batched._state:  # the same V̂(0) in every row as in the one-row runs
            batched._state["V"][:] = batched._state["V"][0]
        many = batched.predict(batch)[0]
        np.testing.assert_allclose(one, many, rtol=1e-5, atol=1e-6, err_msg=name)


def test_wheel_torques_and_wheel_space_inertia_of_the_input_matrix():
    """``rigid.wheel_torques`` is ``B̄⁻¹`` (it inverts ``rigid.generalized_force`` without friction
    and disturbance), ``rigid.wheel_space_inertia`` the diagonal of ``B̄⁻¹ M̄ B̄⁻ᵀ``."""
    p = get_robot("fierro_lewis").replace(viscous_friction=0.0, coulomb_friction=0.0)
    rng = np.random.default_rng(2)
    tau_r, tau_l, om_r, om_l = rng.normal(size=(4, 10))
    q_v, q_w = generalized_force(Inputs(tau_r, tau_l), om_r, om_l, p)
    np.testing.assert_allclose(wheel_torques(q_v, q_w, p), (tau_r, tau_l), rtol=1e-12)
    r, b = p.wheel_radius, p.half_track
    b_bar = np.array([[1.0, 1.0], [b, -b]]) / r
    b_inv = np.linalg.inv(b_bar)
    j = b_inv @ np.diag([p.mass_eff, p.inertia_eff]) @ b_inv.T
    np.testing.assert_allclose(wheel_space_inertia(p), j[0, 0], rtol=1e-12)
    np.testing.assert_allclose(wheel_space_inertia(p), j[1, 1], rtol=1e-12)


def test_nn_weight_rates_match_the_matrix_form():
    """Fierro & Lewis (1997), eqs. (53a)-(53b) written with explicit σ̂ (Nh+1) and σ̂' ((Nh+1) × Nh)
    matrices, one env at a time, equal the batched implementation."""
    rng = np.random.default_rng(1)
    g = NNGains()
    n, nh = 3, g.n_hidden
    x = np.column_stack([np.ones(n), rng.normal(size=(n, 6))])
    wh = rng.normal(size=(n, nh + 1, 2))
    vh = rng.normal(size=(n, 7, nh))
    ec = rng.normal(size=(n, 2))
    _, s, z = nn_forward(x, wh, vh)
    dw, dv = nn_weight_rates(x, s, z, ec, wh, vh, g)
    for i in range(n):
        zi = vh[i].T @ x[i]
        si = 1 / (1 + np.exp(-zi))
        sig = np.concatenate([[1.0], si])
        dsig = np.vstack([np.zeros(nh), np.diag(si * (1 - si))])
        nec = np.linalg.norm(ec[i])
        f_mat, g_mat = g.f_rate * np.eye(nh + 1), g.g_rate * np.eye(7)
        dw_ref = (
            f_mat @ np.outer(sig, ec[i])
            - f_mat @ np.outer(dsig @ vh[i].T @ x[i], ec[i])
            - g.kappa * nec * f_mat @ wh[i]
        )
        dv_ref = g_mat @ np.outer(x[i], dsig.T @ wh[i] @ ec[i]) - g.kappa * nec * g_mat @ vh[i]
        np.testing.assert_allclose(dw[i], dw_ref, rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(dv[i], dv_ref, rtol=1e-10, atol=1e-12)


def test_pi_anti_windup_holds_the_integral_at_the_limit():
    """Clamping anti-windup: while the torque is saturated and the error pushes outward the
    integral stops; it resumes as soon as the error reverses."""
    integ = 0.0
    for _ in range(100):
        tau, integ = pi_step(10.0, integ, kp=1.0, ki=5.0, dt=0.02, limit=2.0)
        assert tau == pytest.approx(2.0)
    assert integ < 0.5  # without anti-windup it would be 100 × 10 × 0.02 = 20
    tau, new = pi_step(-1.0, integ, kp=1.0, ki=5.0, dt=0.02, limit=2.0)
    assert new == pytest.approx(integ - 0.02)
    assert abs(tau) < 2.0
    arr_tau, arr_int = pi_step(
        np.array([10.0, -1.0]), np.array([integ, integ]), 1.0, 5.0, 0.02, 2.0
    )
    assert arr_int[0] == pytest.approx(integ) and arr_int[1] == pytest.approx(new)
    assert arr_tau[1] == pytest.approx(tau)
