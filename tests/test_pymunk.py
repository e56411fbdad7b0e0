"""The pymunk plant (docs/models.md "Pymunk plant"): cross-checks against the analytic plants with
numbers, walls and obstacles, collisions in the env, determinism and pickling in contact."""

from __future__ import annotations

import math
import pickle
import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest

import nh_envs  # noqa: F401  (registers the ids)
from nh_envs.dynamics import flexible, make_plant, rigid
from nh_envs.dynamics.inputs import Inputs
from nh_envs.env import NonholonomicEnv
from nh_envs.params import get_robot, stack_params
from nh_envs.registration import ENV_IDS

pytest.importorskip("pymunk")
from nh_envs.dynamics import pymunk_plant  # noqa: E402
from nh_envs.dynamics.pymunk_plant import DEFAULT_SUBSTEPS, PymunkPlant  # noqa: E402

DT = 0.02
P3DX = get_robot("pioneer_p3dx")


def _profile(robot, t):
    """An open-loop torque profile: the rigid torques of a smooth, gentle (v, ω) schedule
    (v 0.2-0.8 m/s, |ω| <= 0.5 rad/s: lateral acceleration <= 0.4 m/s² << µ_f g)."""
    v, vd = 0.5 + 0.3 * math.sin(0.6 * t), 0.18 * math.cos(0.6 * t)
    w, wd = 0.5 * math.sin(0.9 * t), 0.45 * math.cos(0.9 * t)
    return rigid.inverse_dynamics(v, w, vd, wd, robot, m=math)


def _open_loop(plant, robot, seconds, torque, disturbance=None, pose=(0.0, 0.0, 0.3), v0=0.5):
    s = tuple(plant.initial_state(np.array([pose]), np.array([[v0, 0.0]]), robot)[0][0])
    out = [s]
    for k in range(int(round(seconds / DT))):
        t = k * DT
        d = (0.0, 0.0) if disturbance is None else disturbance(t)
        s, _ = plant.step_scalar(s, torque(t), d, robot, DT)
        out.append(s)
    return np.array(out)


# -- registry, options ---------------------------------------------------------------------
def test_import_is_lazy_and_missing_extra_names_the_install():
    code = "import nh_envs, baselines, sys; assert 'pymunk' not in sys.modules, 'pymunk loaded'"
    subprocess.run([sys.executable, "-c", code], check=True)
    code = (
        "import sys; sys.modules['pymunk'] = None\n"
        "from nh_envs.dynamics import make_plant\n"
        "try:\n    make_plant('pymunk')\nexcept ImportError as e:\n    print(e)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True)
    assert "pip install 'nh-envs[pymunk]'" in out.stdout
    assert isinstance(make_plant("pymunk"), PymunkPlant)


def test_bad_options_raise_clearly():
    with pytest.raises(TypeError, match="epsilon"):
        make_plant("pymunk", epsilon=1e-3)
    with pytest.raises(TypeError, match="epsilon"):
        gym.make("nh_envs/Tracking-v0", plant="pymunk", epsilon=1e-3)
    with pytest.raises(ValueError, match="grip"):
        make_plant("pymunk", grip=0.0)
    with pytest.raises(ValueError, match="grip"):
        make_plant("pymunk", grip=math.nan)
    with pytest.raises(ValueError, match="list of dicts"):
        make_plant("pymunk", obstacles={"type": "circle"})
    with pytest.raises(ValueError, match=r"obstacles\[0\]\['type'\]"):
        make_plant("pymunk", obstacles=[{"type": "triangle", "center": [0, 0]}])
    with pytest.raises(TypeError, match="colour"):
        make_plant(
            "pymunk", obstacles=[{"type": "circle", "center": [0, 0], "radius": 1, "colour": "red"}]
        )
    with pytest.raises(ValueError, match=r"obstacles\[1\]\['radius'\] must be > 0"):
        make_plant(
            "pymunk",
            obstacles=[
                {"type": "circle", "center": [0, 0], "radius": 1},
                {"type": "circle", "center": [0, 0], "radius": -1},
            ],
        )
    with pytest.raises(ValueError, match="size"):
        make_plant("pymunk", obstacles=[{"type": "box", "center": [0, 0], "size": [1, 0]}])
    with pytest.raises(ValueError, match="center"):
        make_plant("pymunk", obstacles=[{"type": "box", "center": [0], "size": [1, 1]}])
    with pytest.raises(ValueError, match="arena"):
        make_plant("pymunk", arena=-1.0)
    with pytest.raises(ValueError, match="arena"):
        make_plant("pymunk", arena=[1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="footprint"):
        make_plant("pymunk", footprint=[0.5, -0.1])
    with pytest.raises(ValueError, match="n_substeps"):
        make_plant("pymunk", n_substeps=0)
    make_plant("pymunk", arena=math.inf)  # no walls is allowed


# -- cross-check 1: the rigid plant at high grip and low lateral acceleration --------------------
@pytest.mark.parametrize(
    ("robot", "friction", "disturbed"),
    [
        ("pioneer_p3dx", None, False),  # wheel inertia I_w > 0
        ("pioneer_p3dx", (0.02, 0.1), True),  # shaft friction (viscous + Coulomb), τ_d
        ("fierro_lewis", None, False),  # centre of mass 0.1 m ahead of the axle, I_w = 0
    ],
)
def test_matches_rigid_plant_at_high_grip(robot, friction, disturbed):
    """10 s of the same open-loop torques on the pymunk (µ_f = 1) and rigid plants.

    Tolerance: 1 cm in position and 1 mrad in heading over 10 s at the default 10 substeps
    (h = 2 ms). Measured (position / heading): 1.5 mm / 0.51 mrad (P3-DX), 2.0 mm / 0.93 mrad
    (P3-DX with friction and disturbance), 1.3 mm / 0.54 mrad (Fierro-Lewis); with the lateral
    impulse along the end-pose axle (the earlier scheme) 3.6 mm / 0.51, 2.4 mm / 0.93 and
    3.6 mm / 0.60 mrad. Why not tighter: pymunk moves the chassis with the velocity of the
    start of each substep (semi-implicit Euler, first order: the heading lags by h Δω / 2),
    so the deviation is O(h) while the rigid plant's RK4 is accurate to 1e-6 m; v and ω
    themselves agree to 1e-13 on the frictionless P3-DX. (pymunk's iterative contact solver
    plays no part here: nothing touches.) The deviation halving with h, checked below, shows
    it is discretisation and not a modelling difference.
    """
    p = get_robot(robot)
    if friction is not None:
        p = p.replace(viscous_friction=friction[0], coulomb_friction=friction[1])
    dist = (lambda t: (1.0 * math.sin(2 * t), 0.5 * math.cos(3 * t))) if disturbed else None

    def torque(t):
        return _profile(p, t)

    ref = _open_loop(make_plant("rigid"), p, 10.0, torque, dist)
    errs = {}
    for n_sub in (DEFAULT_SUBSTEPS, 2 * DEFAULT_SUBSTEPS):
        plant = make_plant("pymunk", grip=1.0, n_substeps=n_sub)
        pm = _open_loop(plant, p, 10.0, torque, dist)
        errs[n_sub] = np.max(np.hypot(pm[:, 0] - ref[:, 0], pm[:, 1] - ref[:, 1]))
        if n_sub == DEFAULT_SUBSTEPS:
            assert errs[n_sub] < 1e-2
            assert np.max(np.abs(pm[:, 2] - ref[:, 2])) < 1e-3
            np.testing.assert_allclose(pm[:, 5], ref[:, 5], atol=2e-3)  # v [m/s]
            np.testing.assert_allclose(pm[:, 7], ref[:, 6], atol=2e-3)  # ω [rad/s]
            assert np.all(pm[:, 6] == 0.0)  # the tyres grip: no lateral slip at all
            # the lateral acceleration stayed far below the friction limit µ_f g
            assert np.max(np.abs(ref[:, 5] * ref[:, 6])) < 0.1 * 9.81
    ratio = errs[2 * DEFAULT_SUBSTEPS] / errs[DEFAULT_SUBSTEPS]
    assert 0.4 < ratio < 0.6, f"not first order in h: {errs}"


# -- cross-check 2: low grip skids where the rigid plant cannot ----------------------------------
_LOW_GRIP = 0.1


def _sharp_turn(plant, seconds=2.0):
    """From 1 m/s straight, hold τ = (0.25, −0.15) N m: a tightening turn (ω → 3.6 rad/s)."""
    traj = _open_loop(plant, P3DX, seconds, lambda t: (0.25, -0.15), pose=(0.0, 0.0, 0.0), v0=1.0)
    obs = np.array([plant.observe_scalar(tuple(s), P3DX) for s in traj])
    return traj, obs


def test_low_grip_sharp_turn_skids_where_rigid_cannot():
    rig, rig_obs = _sharp_turn(make_plant("rigid"))
    hi, hi_obs = _sharp_turn(make_plant("pymunk", grip=1.0))
    lo, lo_obs = _sharp_turn(make_plant("pymunk", grip=_LOW_GRIP))
    # the rigid plant demands a lateral acceleration v ω of 4 m/s², 4x what µ_f = 0.1 can give
    demand = np.max(np.abs(rig_obs[:, 0] * rig_obs[:, 1]))
    assert demand > 3.0 * _LOW_GRIP * 9.81
    assert np.all(rig_obs[:, 4] == 0.0)  # and has no slip by construction
    # high grip (µ_f g = 9.8 m/s² > 4 m/s²): no slip, the rigid trajectory (within 2 cm)
    assert np.all(hi_obs[:, 4] == 0.0)
    assert np.max(np.hypot(*(hi[:, :2] - rig[:, :2]).T)) < 0.02
    # low grip: the robot skids (measured: max |w| = 0.67 m/s) and leaves the rigid path by
    # more than half a metre (measured: 0.78 m at 2 s)
    assert np.max(np.abs(lo_obs[:, 4])) > 0.5
    assert np.hypot(*(lo[-1, :2] - rig[-1, :2])) > 0.5
    # the friction limit caps the lateral acceleration near µ_f g (measured max v ω 1.95 m/s²,
    # the yaw rate carrying the velocity vector slower than the body turns)
    assert np.max(np.abs(lo_obs[:, 0] * lo_obs[:, 1])) < demand / 1.5


def test_flexible_plant_with_grip_skids_alike():
    lo, lo_obs = _sharp_turn(make_plant("pymunk", grip=_LOW_GRIP))
    fx, fx_obs = _sharp_turn(flexible.FlexiblePlant(epsilon=1e-3, grip=_LOW_GRIP))
    fx_hi, fx_hi_obs = _sharp_turn(flexible.FlexiblePlant(epsilon=1e-3, grip=1.0))
    # same qualitative behaviour, and close in numbers (measured: max |w| 0.668 vs 0.668 m/s,
    # end points 3.6 cm apart after 2 s), from two unrelated models of tyre saturation
    w_pm, w_fx = np.max(np.abs(lo_obs[:, 4])), np.max(np.abs(fx_obs[:, 4]))
    assert w_fx > 0.5
    assert abs(w_fx - w_pm) < 0.1 * w_pm
    assert np.hypot(*(fx[-1, :2] - lo[-1, :2])) < 0.1
    # with grip the flexible plant's creep slip stays small (measured 0.017 m/s at ε = 1e-3)
    assert np.max(np.abs(fx_hi_obs[:, 4])) < 0.05


# -- cross-check 3: far outside the linear range, the full-torque spin ------------------------
_SPIN_S = 20.0
_FL = get_robot("fierro_lewis")


def _spin(plant, robot):
    """20 s of τR = +τ_max, τL = −τ_max from rest at the origin: the state trajectory."""
    lim = robot.torque_limit
    return _open_loop(plant, robot, _SPIN_S, lambda t: (lim, -lim), pose=(0.0, 0.0, 0.0), v0=0.0)


def _spin_moment(robot):
    """(B̄τ)_ω = 2 b τ_max / r [N m] of the spin torques ((B̄τ)_v = 0)."""
    return 2.0 * robot.half_track * robot.torque_limit / robot.wheel_radius


def _trapezoid(y):
    return DT * float(np.sum(0.5 * (y[1:] + y[:-1])))


def test_full_torque_spin_matches_rigid_at_high_grip():
    """fierro_lewis (a = 0.1 m), 20 s of full spin torque from rest ((B̄τ)_ω = 3000 N m). The
    gyroscopic coupling of Fierro & Lewis (1997), eq. (11) turns the spin into forward speed,
    M̄₁₁ v̇ = m a ω², M̄₂₂ ω̇ = (B̄τ)_ω − m a ω v: ω peaks at 73 rad/s at 0.16 s and falls to
    7.92 rad/s while v reaches 379 m/s, and ½ νᵀ M̄ ν gains exactly the torque work (C is
    skew). That motion needs a lateral acceleration v ω + a ω̇ of the centre of mass of up to
    4387 m/s² (447 g), so "high grip" here is µ_f = 1000: the pymunk tyres never skid.

    Measured at 20 s, v [m/s] / ω [rad/s]: rigid 378.635 / 7.92494; pymunk at 10, 20, 40, 80
    substeps 378.666 / 7.92449, 378.639 / 7.92486, 378.634 / 7.92494, 378.634 / 7.92495 (the
    same for any µ_f ≥ 1000). Largest deviations over the run (10 substeps): 0.31 m/s in v,
    0.26 rad/s in ω, 3.7 m in position (on a 7 km path), halving with h. Before the lateral
    impulse acted along the mid-substep axle, the projection's drag stalled pymunk at
    99.97 m/s / 30.0 rad/s (10 substeps; 356 / 8.43 at 160), losing 97 % of the torque work.
    """
    p, g = _FL, flexible.FlexibleParams().g
    rig = _spin(make_plant("rigid"), p)
    v, om = rig[:, 5], rig[:, 6]
    assert v[-1] == pytest.approx(378.635, abs=1e-3)
    assert om[-1] == pytest.approx(7.92494, abs=1e-5)
    assert np.max(om) == pytest.approx(73.2, abs=0.1)
    # the rigid plant's energy balance: ½ νᵀ M̄ ν = torque work (quadrature error 8e-5)
    work = _spin_moment(p) * _trapezoid(om)
    assert rigid.kinetic_energy(v[-1], om[-1], p) == pytest.approx(work, rel=2e-4)
    # the lateral acceleration the constraint must supply: 447 g at its peak
    _, om_dot = rigid.accelerations(v, om, Inputs(p.torque_limit, -p.torque_limit), p)
    demand = np.max(np.abs(v * om + p.com_offset * om_dot)) / g
    assert 440.0 < demand < 455.0

    errs = {}
    for n_sub in (10, 20, 40, 80):
        pm = _spin(make_plant("pymunk", grip=1000.0, n_substeps=n_sub), p)
        assert np.all(pm[:, 6] == 0.0)  # the tyres grip: the constraint holds at every state
        errs[n_sub] = (
            np.max(np.abs(pm[:, 5] - v)),
            np.max(np.abs(pm[:, 7] - om)),
            np.max(np.hypot(pm[:, 0] - rig[:, 0], pm[:, 1] - rig[:, 1])),
        )
        if n_sub == 10:
            assert pm[-1, 5] == pytest.approx(v[-1], abs=0.05)  # measured +0.031 m/s
            assert pm[-1, 7] == pytest.approx(om[-1], abs=1e-3)  # measured −4.5e-4 rad/s
            assert errs[10][0] < 0.35 and errs[10][1] < 0.3 and errs[10][2] < 4.0
            # energy: the torque work to 5e-4 (quadrature included); the projection lost 97 %
            work = _spin_moment(p) * _trapezoid(pm[:, 7])
            assert rigid.kinetic_energy(pm[-1, 5], pm[-1, 7], p) == pytest.approx(work, rel=1e-3)
            np.testing.assert_array_equal(
                _spin(make_plant("pymunk", grip=1e6, n_substeps=10), p), pm
            )
    # first order in h (measured ratios: v 0.34, 0.40, 0.50; ω 0.46, 0.47, 0.48)
    for k in range(3):
        ratios = [errs[2 * n][k] / errs[n][k] for n in (10, 20, 40)]
        assert all(0.3 < q < 0.6 for q in ratios), (k, errs)
        assert 0.4 < ratios[-1] < 0.6, (k, errs)
    # below the 447 g demand the tyres skid for a while (measured max |w| 5.6 m/s at µ_f = 400)
    lo = _spin(make_plant("pymunk", grip=400.0), p)
    assert np.max(np.abs(lo[:, 6])) > 1.0


def test_full_torque_spin_in_place_p3dx():
    """P3-DX (a = 0): the spin torques turn the robot in place, with no lateral force at all,
    so even µ_f = 1 grips. Both plants give v = 0 and ω = t (B̄τ)_ω / M̄₂₂ (535.276 rad/s at
    20 s, 1.07 rad per pymunk substep) to 1e-12; pymunk's heading lags the rigid one by
    exactly h ω / 2 (0.54 rad at 20 s, 5e-5 of the turn), the first-order pose update."""
    rig = _spin(make_plant("rigid"), P3DX)
    pm = _spin(make_plant("pymunk"), P3DX)
    om_exact = _SPIN_S * _spin_moment(P3DX) / P3DX.inertia_eff
    assert om_exact == pytest.approx(535.276, abs=1e-3)
    assert rig[-1, 6] == pytest.approx(om_exact, rel=1e-12)
    np.testing.assert_allclose(pm[:, 7], rig[:, 6], rtol=1e-12, atol=1e-9)
    assert np.all(rig[:, 5] == 0.0) and np.all(pm[:, 5:7] == 0.0)
    assert np.all(pm[:, :2] == 0.0) and np.all(rig[:, :2] == 0.0)
    h = DT / DEFAULT_SUBSTEPS
    np.testing.assert_allclose(rig[:, 2] - pm[:, 2], h * rig[:, 6] / 2, rtol=1e-6, atol=1e-9)


def test_full_torque_spin_skids_at_dry_grip_and_reports_the_slip():
    """At the default µ_f = 1 the same fierro_lewis spin needs m a ω̇ = 600 N of lateral force
    from the first substep, against µ_f m g = 98 N: the tyres skid at once and the body spins
    about its centre of mass (P0 circles it: slip w = −a ω, v ≈ 0), so the spin no longer
    drives the robot forward and nothing brakes it but the friction's moment:
    I_G ω̇ = (B̄τ)_ω − µ_f m g a, ω(20 s) = 12204.9 rad/s (measured: the same to 3e-11), where
    the rigid plant, which cannot slip, gives 7.92 rad/s. Energy: the torque work is the
    kinetic energy plus the Coulomb dissipation ∫ µ_f m g |w| dt (0.33 % of it), to 1e-7."""
    p, g = _FL, flexible.FlexibleParams().g
    m, a = p.mass, p.com_offset
    env = NonholonomicEnv(
        "tracking",
        plant="pymunk",
        robot="fierro_lewis",
        grip=1.0,
        duration=_SPIN_S,
        max_error=1e9,
        arena=math.inf,
    )
    env.reset(seed=0, options={"pose": (0.0, 0.0, 0.0)})
    states, slips, trunc = [env.state], [], False
    while not trunc:
        _, _, term, trunc, info = env.step(np.array([1.0, -1.0]))
        assert not term
        states.append(env.state)
        slips.append(info["measurement"]["slip"])
    s, slip = np.array(states), np.array(slips)
    assert len(s) == int(round(_SPIN_S / DT)) + 1
    u, w, om = s[:, 5], s[:, 6], s[:, 7]
    np.testing.assert_array_equal(slip[:, 0], w[1:])  # the skid, reported as lateral slip
    assert np.all(slip[:, 1:] == 0.0)
    om_skid = _SPIN_S * (_spin_moment(p) - g * m * a) / p.inertia
    assert om_skid == pytest.approx(12204.9, abs=0.1)
    assert om[-1] == pytest.approx(om_skid, rel=1e-8)
    late = slice(int(round(1.0 / DT)), None)  # once the spin dominates the friction
    np.testing.assert_allclose(w[late], -a * om[late], rtol=0.05)
    assert w[-1] == pytest.approx(-a * om[-1], rel=1e-3)
    assert np.max(np.abs(u)) < 1.0  # measured 0.76 m/s (rigid: 379 m/s)
    # energy balance: torque work = kinetic energy (with the slip) + Coulomb dissipation
    kinetic = 0.5 * (m * u * u + m * w * w + 2 * m * a * w * om + (p.inertia + m * a * a) * om**2)
    work = _spin_moment(p) * _trapezoid(om)
    dissipated = g * m * _trapezoid(np.abs(w))
    assert dissipated / work == pytest.approx(g * m * a / _spin_moment(p), rel=1e-3)
    assert kinetic[-1] + dissipated == pytest.approx(work, rel=1e-6)
    steps = _spin_moment(p) * DT * 0.5 * (om[1:] + om[:-1]) - np.diff(kinetic)
    assert np.all(steps >= 0.0)  # no step creates energy: the friction only dissipates


# -- cross-check 4: walls and obstacles ---------------------------------------------------------
def _drive(plant, pose, steps, torque=(1.0, 1.0)):
    lim = P3DX.torque_limit
    states, events = plant.initial_state(np.array([pose]), np.zeros((1, 2)), P3DX)
    s = tuple(states[0])
    traj, flags = [s], [bool(events["collision"][0])]
    for _ in range(steps):
        s, ev = plant.step_scalar(s, (torque[0] * lim, torque[1] * lim), (0.0, 0.0), P3DX, DT)
        traj.append(s)
        flags.append(ev["collision"])
    return np.array(traj), np.array(flags)


def test_straight_run_into_a_wall_is_stopped_and_reported():
    plant = make_plant("pymunk", arena=2.0)
    half_len = pymunk_plant.footprint_size(None, P3DX.half_track)[0] / 2
    traj, hit = _drive(plant, (0.0, 0.0, 0.0), 150)  # full torque: 1.9 m/s at the wall
    front = traj[:, 0] + half_len
    first = int(np.argmax(hit))
    assert hit.any() and not hit[:first].any()
    assert front[first - 1] < 2.0  # no collision reported before the chassis reaches the wall
    assert np.all(hit[first:])  # still pressed against it
    assert np.max(front) < 2.0 + 5e-3  # stopped: at most 5 mm into the wall (measured 1.3 mm)
    assert np.max(np.abs(traj[first + 5 :, 5])) < 0.01  # and at rest (the last drive impulse)
    assert np.ptp(traj[first + 25 :, 0]) < 1e-3
    assert np.max(np.abs(traj[:, 1])) < 1e-6  # head-on: no sideways motion


@pytest.mark.parametrize(
    "obstacle",
    [
        {"type": "circle", "center": [1.5, 0.0], "radius": 0.3},
        {"type": "box", "center": [1.5, 0.0], "size": [0.2, 1.0], "angle": 0.3},
    ],
)
def test_obstacles_stop_the_robot(obstacle):
    plant = make_plant("pymunk", obstacles=[obstacle])
    traj, hit = _drive(plant, (0.0, 0.0, 0.0), 100, torque=(0.5, 0.5))
    assert hit.any() and not hit[0]
    assert np.max(traj[:, 0]) < 1.5  # P0 never reaches the obstacle's centre
    free, free_hit = _drive(make_plant("pymunk"), (0.0, 0.0, 0.0), 100, torque=(0.5, 0.5))
    assert not free_hit.any() and free[-1, 0] > 2.0  # without it the robot drives on


def test_start_overlap_is_reported_at_reset():
    obst = [{"type": "circle", "center": [0.3, 0.0], "radius": 0.1}]
    env = NonholonomicEnv("parking", plant="pymunk", obstacles=obst, duration=1.0)
    _, info = env.reset(seed=0, options={"pose": (0.0, 0.0, 0.0)})
    assert info["collision"] is True
    _, info = env.reset(seed=0, options={"pose": (-1.0, 0.0, 0.0)})
    assert info["collision"] is False


def test_start_overlap_flags_do_not_depend_on_the_batch():
    """initial_state reports each row's own start overlap, whatever its index in the batch
    (the vector env sets a subset of rows at autoreset), and the vector env reports it."""
    obst = [{"type": "circle", "center": [0.3, 0.0], "radius": 0.1}]
    plant = make_plant("pymunk", obstacles=obst)
    assert PymunkPlant.event_names == ("collision",)
    assert plant.n_substeps(P3DX) == DEFAULT_SUBSTEPS
    assert make_plant("pymunk", n_substeps=4).n_substeps(P3DX) == 4
    poses = np.array([[-1.0, 0.0, 0.0], [0.0, 0.0, 0.0], [1.5, 1.5, 0.0]])
    _, events = plant.initial_state(poses, np.zeros((3, 2)), P3DX)
    assert events["collision"].tolist() == [False, True, False]
    for i in (2, 1, 0):
        _, ev = plant.initial_state(poses[i : i + 1], np.zeros((1, 2)), P3DX)
        assert ev["collision"].tolist() == [events["collision"][i]]
    venv = gym.make_vec(
        "nh_envs/Parking-v0",
        num_envs=2,
        vectorization_mode="vector_entry_point",
        plant="pymunk",
        obstacles=obst,
    )
    _, info = venv.reset(seed=0, options={"pose": (0.0, 0.0, 0.0)})
    assert info["collision"].tolist() == [True, True]
    venv.close()


def test_collision_terminates_parking_and_optionally_tracking():
    kw = {"plant": "pymunk", "arena": 1.0, "duration": 5.0}
    for task, terminates in (("parking", True), ("tracking", False)):
        env = NonholonomicEnv(task, **kw)
        _, info = env.reset(seed=0, options={"pose": (0.0, 0.0, 0.0)})
        assert info["collision"] is False
        for _ in range(200):
            _, _, term, trunc, info = env.step(np.array([1.0, 1.0]))
            if info["collision"] or term or trunc:
                break
        assert info["collision"] is True, task
        assert term is terminates
    env = NonholonomicEnv("tracking", collision_terminates=True, **kw)
    env.reset(seed=0, options={"pose": (0.0, 0.0, 0.0)})
    for _ in range(200):
        _, _, term, _, info = env.step(np.array([1.0, 1.0]))
        if term:
            break
    assert term and info["collision"]


def test_parking_obstacles_starts_are_clear():
    env = gym.make("nh_envs/ParkingObstacles-v0").unwrapped
    hits = sum(env.reset(seed=s)[1]["collision"] for s in range(3000))
    assert hits == 0
    # the worst case: start-box corners and edge midpoints, every heading
    plant = env.plant
    for x in (-2.0, 0.0, 2.0):
        for y in (-2.0, 0.0, 2.0):
            if x == y == 0.0:
                continue
            for th in np.linspace(0, math.pi, 13):
                _, events = plant.initial_state(np.array([[x, y, th]]), np.zeros((1, 2)), P3DX)
                assert not events["collision"][0], (x, y, th)
    kw = ENV_IDS["nh_envs/ParkingObstacles-v0"]
    assert kw["plant"] == "pymunk" and len(kw["obstacles"]) == 8


# -- env contract ---------------------------------------------------------------------------------
@pytest.mark.parametrize("observation", ["task", "measurement"])
def test_check_env_tracking_on_pymunk(observation):
    from gymnasium.utils.env_checker import check_env

    env = gym.make("nh_envs/Tracking-v0", plant="pymunk", duration=2.0, observation=observation)
    check_env(env.unwrapped, skip_render_check=True)


def test_state_layout_and_measurement():
    env = NonholonomicEnv("tracking", plant="pymunk", observation="measurement", duration=2.0)
    _, info = env.reset(seed=0, options={"pose": (1.0, -2.0, 0.5), "velocity": (0.3, -0.1)})
    assert info["measurement"]["pose"] == pytest.approx((1.0, -2.0, 0.5))
    assert info["measurement"]["velocity"] == pytest.approx((0.3, -0.1))
    assert env.state == pytest.approx((1.0, -2.0, 0.5, 0.0, 0.0, 0.3, 0.0, -0.1))
    for _ in range(20):
        _, _, _, _, info = env.step(np.array([0.4, 0.1]))
    m, s, p = info["measurement"], env.state, env.true_robot
    assert len(s) == pymunk_plant.STATE_DIM
    assert m["pose"][:2] == pytest.approx(s[:2]) and m["wheel_angles"] == pytest.approx(s[3:5])
    assert m["velocity"] == pytest.approx((s[5], s[7]))
    assert m["wheel_speeds"] == pytest.approx(rigid.wheel_speeds(s[5], s[7], p))
    assert m["slip"] == (s[6], 0.0, 0.0)
    # wheel angles integrate the wheel speeds (odometry): r Δφ̄ = distance travelled
    dist = np.sum(np.hypot(np.diff([1.0, s[0]]), np.diff([-2.0, s[1]])))
    assert p.wheel_radius * 0.5 * (s[3] + s[4]) == pytest.approx(dist, rel=0.05)


def test_batched_step_equals_scalar_rows_and_fallback_api():
    rng = np.random.default_rng(0)
    n = 4
    plant = make_plant("pymunk", arena=1.5)
    pose = np.column_stack([rng.uniform(-1, 1, (n, 2)), rng.uniform(-3, 3, n)])
    state, _ = plant.initial_state(pose, rng.uniform(-0.5, 0.5, (n, 2)), P3DX)
    robots = stack_params([P3DX, P3DX.scaled(mass=1.5), P3DX, P3DX.scaled(inertia=0.8)])
    singles = [make_plant("pymunk", arena=1.5) for _ in range(n)]
    public = make_plant("pymunk", arena=1.5)
    public.fast = False  # pymunk's public API: the same numbers
    rows = [tuple(r) for r in state]
    prow = tuple(state[0])
    for _ in range(40):
        tau = rng.uniform(-1, 1, (n, 2)) * P3DX.torque_limit
        new, events = plant.step(state, tau, np.zeros((n, 2)), robots, DT)
        for i in range(n):
            ri = robots.mass[i], robots.inertia[i]
            r_i = P3DX.replace(mass=float(ri[0]), inertia=float(ri[1]))
            rows[i], ev = singles[i].step_scalar(rows[i], tuple(tau[i]), (0.0, 0.0), r_i, DT)
            np.testing.assert_array_equal(new[i], rows[i])
            assert events["collision"][i] == ev["collision"]
        prow, _ = public.step_scalar(prow, tuple(tau[0]), (0.0, 0.0), P3DX, DT)
        np.testing.assert_array_equal(prow, rows[0])
        state = new
    assert events["collision"].shape == (n,)


def test_vector_env_equals_single_envs_through_collisions():
    n, kw = 3, {"plant": "pymunk", "arena": 2.2, "duration": 1.0}
    venv = gym.make_vec(
        "nh_envs/Parking-v0", num_envs=n, vectorization_mode="vector_entry_point", **kw
    )
    singles = [gym.make("nh_envs/Parking-v0", **kw) for _ in range(n)]
    vo, _ = venv.reset(seed=11)
    so = [e.reset(seed=11 + i)[0] for i, e in enumerate(singles)]
    np.testing.assert_array_equal(vo, np.stack(so))
    auto, collisions = [False] * n, 0
    for _ in range(120):
        act = np.ones((n, 2), dtype=np.float32)  # straight ahead, into the walls
        vo, vr, vt, vtr, vinfo = venv.step(act)
        collisions += int(np.sum(vinfo["collision"] & vt))
        for i, e in enumerate(singles):
            if auto[i]:
                o, _ = e.reset()
                r, te, tr = 0.0, False, False
            else:
                o, r, te, tr, _ = e.step(act[i])
            auto[i] = te or tr
            np.testing.assert_array_equal(vo[i], o)
            assert vr[i] == r and (vt[i], vtr[i]) == (te, tr)
    assert collisions >= 3  # the episodes did end on the walls
    venv.close()


def test_determinism_and_pickle_while_in_contact():
    env = gym.make(
        "nh_envs/Parking-v0", plant="pymunk", arena=1.0, collision_terminates=False, duration=10.0
    )
    env.reset(seed=2, options={"pose": (0.0, 0.0, 0.2)})
    for _ in range(40):
        _, _, _, _, info = env.step(np.array([1.0, 0.9], dtype=np.float32))
    assert info["collision"]  # pressed against the wall, sliding along it
    env2 = pickle.loads(pickle.dumps(env))
    for k in range(40):
        a = np.array([1.0, 0.6 + 0.01 * k], dtype=np.float32)
        o1, r1, _, _, i1 = env.step(a)
        o2, r2, _, _, i2 = env2.step(a)
        np.testing.assert_array_equal(o1, o2)
        assert r1 == r2 and i1["collision"] == i2["collision"]
    # the plant is a function of the state: the same state stepped twice, in contact
    plant, u = env.unwrapped.plant, env.unwrapped
    s = u.state
    a, _ = plant.step_scalar(s, (3.0, 2.0), (0.0, 0.0), u.true_robot, DT)
    plant.step_scalar(a, (-3.0, 3.0), (0.0, 0.0), u.true_robot, DT)
    b, _ = plant.step_scalar(s, (3.0, 2.0), (0.0, 0.0), u.true_robot, DT)
    assert a == b
    pickle.loads(pickle.dumps(plant))  # the plant alone pickles too (spaces rebuilt)


# -- suite rows and the leaderboard's sim-to-sim gap ---------------------------------------------
def test_suite_pymunk_rows_pair_with_rigid_rows():
    from nh_envs.bench import leaderboard, suites

    rows = suites.get_suite("default")
    pairs = leaderboard.sim_to_sim_pairs(rows)
    assert [p.name for _, p in pairs] == [
        "pymunk_circle",
        "pymunk_lemniscate",
        "pymunk_spline_9001",
        "pymunk_path_lemniscate",
        "pymunk_parking",
    ]
    for rig, pym in pairs:
        assert pym.name == f"pymunk_{rig.name}" and pym.seeds == rig.seeds
        assert pym.group == "pymunk" and "plant" not in rig.env_kwargs
    assert all(sc.group == "pymunk" for sc in suites.PYMUNK_SCENARIOS)
    assert "parking_obstacles" in {sc.name for sc in rows}


def test_leaderboard_reports_the_sim_to_sim_gap(tmp_path):
    from nh_envs.bench import leaderboard, report
    from nh_envs.bench.policies import resolve_policy
    from nh_envs.bench.suites import Scenario

    kw = {"reference": "circle", "radius": 1.0, "speed": 0.5, "duration": 2.0}
    rig = Scenario("c", "nh_envs/Tracking-v0", kw, (1000, 1001), "reference")
    pym = Scenario(
        "pymunk_c", "nh_envs/Tracking-v0", {**kw, "plant": "pymunk"}, (1000, 1001), "pymunk"
    )
    res = leaderboard.run_bench("t", [rig, pym], [resolve_policy("backstepping")])
    gaps = leaderboard.sim_to_sim_gap(res.entries, res.scenarios, ["backstepping"])
    assert len(gaps) == 1
    g = gaps[0]
    by = {e.scenario: e for e in res.entries}
    assert g["rigid_value"] == by["c"].stats["rmse_pos_ss"][0]
    assert g["pymunk_value"] == by["pymunk_c"].stats["rmse_pos_ss"][0]
    assert g["gap"] == g["pymunk_value"] - g["rigid_value"] and g["gap"] != 0.0
    md = tmp_path / "lb.md"
    report.write_markdown(res, str(md), "test")
    text = md.read_text()
    assert "## Sim-to-sim gap" in text
    assert f"| c | backstepping | {report._fmt(g['rigid_value'])} |" in text
