"""Rigid plant: closed-form cases, invariants (Hypothesis) and a Radau cross-check."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from oracles import rigid_reference_solution

from nh_envs.dynamics import rigid
from nh_envs.dynamics.inputs import Inputs
from nh_envs.dynamics.plant import RigidPlant, make_plant
from nh_envs.params import PRESETS, get_robot, stack_params

P3DX = PRESETS["pioneer_p3dx"]
FL = PRESETS["fierro_lewis"]

finite = st.floats(-2.0, 2.0, allow_nan=False)


def _state(v=0.0, w=0.0, th=0.0):
    return rigid.initial_state([[0.0, 0.0, th]], [[v, w]])


# -- parameters ---------------------------------------------------------------------------
@pytest.mark.parametrize(
    "field, value",
    [
        ("mass", 0.0),
        ("mass", -1.0),
        ("inertia", -0.1),
        ("half_track", 0.0),
        ("wheel_radius", math.nan),
        ("wheel_inertia", -1e-3),
        ("torque_limit", 0.0),
        ("coulomb_friction", -1.0),
    ],
)
def test_invalid_params_name_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        dataclasses.replace(P3DX, **{field: value})


def test_presets_and_lookup():
    assert set(PRESETS) >= {"fierro_lewis", "dong_xu", "pioneer_p3dx", "pioneer_p3at"}
    assert get_robot("dong_xu") is PRESETS["dong_xu"]
    # Fierro & Lewis (1997), §5.1 gives I = 5 about P0: I_G + m a^2 = 5
    assert FL.inertia + FL.mass * FL.com_offset**2 == pytest.approx(5.0)
    with pytest.raises(ValueError, match="unknown robot preset"):
        get_robot("nope")
    with pytest.raises(TypeError, match="no field"):
        P3DX.replace(masss=3.0)
    assert P3DX.scaled(mass=1.5).mass == pytest.approx(25.5)
    assert P3DX.replace(mass=20.0).mass_eff == pytest.approx(20.0 + 2 * 0.0023 / 0.095**2)


# -- closed-form cases ----------------------------------------------------------------------
@pytest.mark.parametrize("robot", ["pioneer_p3dx", "fierro_lewis", "dong_xu"])
def test_straight_line_equal_torques(robot):
    """Equal torques from rest: a straight line with v̇ = 2τ/(r m̄) (docs/models.md invariant)."""
    p = PRESETS[robot]
    tau = 0.5 * p.torque_limit
    s = _state()
    for _ in range(50):
        s = rigid.step(s, [[tau, tau]], p, 0.02)
    t = 1.0
    vd = 2 * tau / (p.wheel_radius * p.mass_eff)
    assert s[0, rigid.V] == pytest.approx(vd * t, rel=1e-12)
    assert s[0, rigid.X] == pytest.approx(0.5 * vd * t * t, rel=1e-10)
    assert s[0, rigid.Y] == 0.0 and s[0, rigid.TH] == 0.0 and s[0, rigid.W] == 0.0


def test_turn_in_place_opposite_torques():
    p = P3DX
    s = _state()
    for _ in range(50):
        s = rigid.step(s, [[1.0, -1.0]], p, 0.02)
    assert abs(s[0, rigid.X]) < 1e-14 and abs(s[0, rigid.Y]) < 1e-14
    assert s[0, rigid.V] == pytest.approx(0.0, abs=1e-14)
    wd = 2 * p.half_track * 1.0 / (p.wheel_radius * p.inertia_eff)
    assert s[0, rigid.W] == pytest.approx(wd * 1.0, rel=1e-12)


def test_saturation():
    s = rigid.step(_state(), [[1e3, 1e3]], P3DX, 0.02)
    s2 = rigid.step(_state(), [[P3DX.torque_limit] * 2], P3DX, 0.02)
    np.testing.assert_array_equal(s, s2)


def test_inverse_dynamics_roundtrip():
    p = FL.replace(viscous_friction=0.02, coulomb_friction=0.1, wheel_inertia=0.01)
    v, w, vd, wd = 0.3, -0.4, 0.7, 1.1
    tr, tl = rigid.inverse_dynamics(v, w, vd, wd, p, m=math)
    got = rigid.accelerations(v, w, Inputs(tr, tl), p, math)
    assert got == pytest.approx((vd, wd), rel=1e-12)


# -- invariants (Hypothesis) --------------------------------------------------------------------
@settings(max_examples=40, deadline=None)
@given(v=finite, w=finite, th=st.floats(-3.1, 3.1))
def test_energy_conserved_without_torque_or_friction(v, w, th):
    p = FL  # a != 0: the gyroscopic terms must do no work
    s = _state(v, w, th)
    e0 = rigid.kinetic_energy(v, w, p)
    for _ in range(100):
        s = rigid.step(s, [[0.0, 0.0]], p, 0.01, n_sub=4)
    e1 = rigid.kinetic_energy(s[0, rigid.V], s[0, rigid.W], p)
    assert e1 == pytest.approx(e0, rel=1e-7, abs=1e-12)


@settings(max_examples=30, deadline=None)
@given(tr=finite, tl=finite, v=finite, w=finite, th=st.floats(-3.1, 3.1))
def test_lateral_velocity_is_zero(tr, tl, v, w, th):
    s = _state(v, w, th)
    ds = rigid.rhs(s, np.array([[tr, tl]]), np.zeros((1, 2)), P3DX)[0]
    lateral = -math.sin(th) * ds[rigid.X] + math.cos(th) * ds[rigid.Y]
    assert abs(lateral) < 1e-12
    assert ds[rigid.X] * math.cos(th) + ds[rigid.Y] * math.sin(th) == pytest.approx(v, abs=1e-12)


@settings(max_examples=20, deadline=None)
@given(
    data=st.lists(st.tuples(finite, finite, finite, finite), min_size=1, max_size=6),
)
def test_batched_equals_row_by_row_and_scalar(data):
    p = FL.replace(viscous_friction=0.02, coulomb_friction=0.1)
    arr = np.array(data)
    s = rigid.initial_state(np.c_[arr[:, :2], np.zeros(len(arr))], arr[:, 2:4])
    tau = np.c_[arr[:, 0] * 10, arr[:, 1] * 10]
    plant = RigidPlant()
    zero = np.zeros_like(tau)
    batched, _ = plant.step(s, tau, zero, p, 0.02)
    for i in range(len(arr)):
        row, _ = plant.step(s[i : i + 1], tau[i : i + 1], zero[i : i + 1], p, 0.02)
        np.testing.assert_array_equal(row, batched[i : i + 1])
        sc, _ = plant.step_scalar(tuple(s[i]), tuple(tau[i]), (0.0, 0.0), p, 0.02)
        np.testing.assert_allclose(sc, batched[i], rtol=1e-12, atol=1e-14)
    # batched parameters (one robot per row) give the same rows
    bp = stack_params([p] * len(arr))
    np.testing.assert_allclose(plant.step(s, tau, zero, bp, 0.02)[0], batched, rtol=1e-14)


@settings(max_examples=20, deadline=None)
@given(phi=st.floats(-3.1, 3.1), dx=finite, dy=finite)
def test_dynamics_invariant_to_rigid_motion(phi, dx, dy):
    """Rotating and translating the start rotates and translates the trajectory."""
    s = rigid.initial_state([[0.1, -0.2, 0.3]], [[0.4, 0.5]])
    c, sn = math.cos(phi), math.sin(phi)
    s2 = s.copy()
    s2[0, 0], s2[0, 1] = c * 0.1 - sn * -0.2 + dx, sn * 0.1 + c * -0.2 + dy
    s2[0, 2] = 0.3 + phi
    for _ in range(20):
        s = rigid.step(s, [[0.3, -0.1]], P3DX, 0.02)
        s2 = rigid.step(s2, [[0.3, -0.1]], P3DX, 0.02)
    x, y = s[0, 0], s[0, 1]
    assert s2[0, 0] == pytest.approx(c * x - sn * y + dx, abs=1e-10)
    assert s2[0, 1] == pytest.approx(sn * x + c * y + dy, abs=1e-10)
    np.testing.assert_allclose(s2[0, 5:], s[0, 5:], atol=1e-12)


# -- against scipy's Radau --------------------------------------------------------------
def open_loop_torque(k: int, dt: float, lim: float) -> tuple[float, float]:
    """A profile that accelerates, turns both ways and brakes (held over each period)."""
    t = k * dt
    base = 0.6 * lim * math.sin(0.4 * t)
    turn = 0.3 * lim * math.sin(1.3 * t + 0.5)
    return base + turn, base - turn


@pytest.mark.parametrize(
    "robot, coulomb, n_sub",
    [
        # the plant's default substeps (None): 1 with viscous shaft friction only (measured
        # 4.0e-7 m P3-DX, 8.1e-8 m F-L); 8 with the tanh Coulomb term (Ω_s = 0.1 rad/s), which
        # bends sharply at each wheel reversal (measured 1.2e-7 m and 3.0e-7 m)
        ("pioneer_p3dx", 0.0, None),
        ("fierro_lewis", 0.0, None),
        ("pioneer_p3dx", 0.05, None),
        ("fierro_lewis", 0.05, None),
    ],
)
def test_matches_radau(robot, coulomb, n_sub):
    """10 s of open-loop torque against solve_ivp(Radau, rtol=1e-10): ≤ 1e-6 m (docs/models.md)."""
    p = get_robot(robot).replace(viscous_friction=0.02, coulomb_friction=coulomb)
    dt, steps = 0.02, 500
    plant = make_plant("rigid", n_substeps=n_sub)
    s, _ = plant.initial_state(np.zeros((1, 3)), np.zeros((1, 2)), p)
    torques = np.array([open_loop_torque(k, dt, min(p.torque_limit, 3.0)) for k in range(steps)])
    ref, _ = rigid_reference_solution(s[0], torques, p, dt, rtol=1e-10, atol=1e-12)
    worst = 0.0
    for k in range(steps):
        s, _ = plant.step(s, torques[k : k + 1], np.zeros((1, 2)), p, dt)
        y = ref[k + 1]
        worst = max(worst, math.hypot(s[0, 0] - y[0], s[0, 1] - y[1]))
    assert worst <= 1e-6, worst
    assert math.hypot(y[0], y[1]) > 1.0  # the profile really drove somewhere


def test_plant_registry_errors():
    with pytest.raises(ValueError, match="unknown plant"):
        make_plant("tank")
    with pytest.raises(TypeError, match="unknown option"):
        make_plant("rigid", epsilon=1e-3)
    with pytest.raises(ValueError, match="n_substeps"):
        make_plant("rigid", n_substeps=0)


def test_robotparams_is_frozen_and_slotted():
    with pytest.raises(dataclasses.FrozenInstanceError):
        P3DX.mass = 3.0  # type: ignore[misc]
    assert not hasattr(P3DX, "__dict__")


def test_plant_contract_events_substeps_and_saturation():
    """The plant contract (nh_envs.dynamics.plant): no events on the analytic plants (the one
    shared empty mapping), the substep policy and its override, torques saturated once."""
    from nh_envs.dynamics.plant import NO_EVENTS

    p = P3DX
    big, lim = np.full((2, 2), 1e3), np.full((2, 2), p.torque_limit)
    for name in ("rigid", "flexible"):
        plant = make_plant(name)
        assert plant.event_names == () and plant.fixed_substeps is None
        s, ev = plant.initial_state(np.zeros((2, 3)), np.ones((2, 2)), p)
        assert ev is NO_EVENTS
        s1, ev = plant.step(s, big, np.zeros((2, 2)), p, 0.02)
        assert ev is NO_EVENTS
        np.testing.assert_array_equal(s1, plant.step(s, lim, np.zeros((2, 2)), p, 0.02)[0])
        sc, ev = plant.step_scalar(tuple(s[0]), (1e3, 1e3), (0.0, 0.0), p, 0.02)
        assert ev is NO_EVENTS
        np.testing.assert_allclose(sc, s1[0], rtol=1e-12, atol=1e-14)
        fixed = make_plant(name, n_substeps=3)
        assert fixed.fixed_substeps == 3 and fixed.n_substeps(p) == 3
    coulomb = p.replace(coulomb_friction=0.05)
    assert RigidPlant().n_substeps(p) == 1 and RigidPlant().n_substeps(coulomb) == 8
    assert RigidPlant().n_substeps(stack_params([p, coulomb])) == 8
    assert make_plant("flexible").n_substeps(p) == 2


@pytest.mark.parametrize("plant", ["rigid", "flexible", "pymunk"])
def test_plant_states_are_named(plant):
    """The single env's plant state is the plant's State (a NamedTuple of floats whose fields
    are the layout), the applied torque a WheelPair, and a batch's columns take the same names."""
    import pickle

    import gymnasium as gym

    from nh_envs.dynamics import WheelPair

    if plant == "pymunk":
        pytest.importorskip("pymunk")
    env = gym.make("nh_envs/Tracking-v0", plant=plant).unwrapped
    env.reset(seed=0)
    env.step(np.array([0.3, -0.2], dtype=np.float32))
    s = env.episode_state.plant
    assert type(s) is env.plant.State and len(s) == env.plant.state_dim
    assert s._fields[:5] == ("x", "y", "theta", "phi_r", "phi_l")
    assert all(type(c) is float for c in s)
    assert isinstance(env.episode_state.torque, WheelPair)
    assert env.episode_state.torque.right > 0 > env.episode_state.torque.left
    assert pickle.loads(pickle.dumps(s)) == s
    rows = np.array([s, s])
    cols = env.plant.named(rows.T)
    assert np.array_equal(cols.x, [s.x, s.x]) and np.array_equal(cols[-1], [s[-1], s[-1]])
