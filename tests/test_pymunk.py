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
    (h = 2 ms). Measured: 3.6 mm / 0.22 mrad (P3-DX), 2.4 mm (P3-DX with friction and
    disturbance), 3.6 mm / 0.24 mrad (Fierro-Lewis). Why not tighter: pymunk integrates the
    chassis with semi-implicit (first-order) Euler and the tyre constraint is enforced by an
    impulse per substep (velocity projection), so the deviation is O(h) while the rigid plant's
    RK4 is accurate to 1e-6 m. (pymunk's iterative contact solver plays no part here: nothing
    touches.) The deviation halving with h, checked below, shows it is discretisation and not
    a modelling difference.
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


# -- cross-check 3: walls and obstacles ---------------------------------------------------------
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
    from nh_envs.bench import leaderboard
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
    leaderboard.write_markdown(res, str(md), "test")
    text = md.read_text()
    assert "## Sim-to-sim gap" in text
    assert f"| c | backstepping | {leaderboard._fmt(g['rigid_value'])} |" in text
