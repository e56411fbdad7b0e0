"""The Gymnasium contract of every registered id, kwargs errors, determinism, pickling,
reward shaping, invariance of the task observation, and vector env == single envs."""

from __future__ import annotations

import math
import pickle

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import nh_envs  # noqa: F401  (registers the ids)
from nh_envs.env import MEASUREMENT_NAMES, NonholonomicEnv
from nh_envs.registration import ENV_IDS

ALL_IDS = sorted(ENV_IDS)
FAST = {"duration": 2.0}


def _make(env_id: str, **kw):
    return gym.make(env_id, **{**FAST, **kw})


@pytest.mark.parametrize("env_id", ALL_IDS)
@pytest.mark.parametrize("observation", ["task", "measurement"])
def test_gymnasium_check_env(env_id, observation):
    env = _make(env_id, observation=observation)
    check_env(env.unwrapped, skip_render_check=True)
    env.close()


@pytest.mark.parametrize("env_id", ALL_IDS)
def test_sb3_check_env(env_id):
    sb3_checker = pytest.importorskip("stable_baselines3.common.env_checker")
    env = _make(env_id)
    sb3_checker.check_env(env.unwrapped, warn=True)
    env.close()


def _rollout(env, seed, n=60, action_seed=1):
    rng = np.random.default_rng(action_seed)
    obs, _ = env.reset(seed=seed)
    out = [obs]
    for _ in range(n):
        obs, r, term, trunc, info = env.step(rng.uniform(-1, 1, 2).astype(np.float32))
        out.append(np.append(obs, [r, term, trunc]))
        if term or trunc:
            obs, _ = env.reset()
    return np.concatenate(out)


@pytest.mark.parametrize("env_id", ALL_IDS)
def test_seeded_determinism_and_pickle(env_id):
    kw = {"noise": {"pose": 0.01, "wheel_speeds": 0.05}, "disturbance": "noise"}
    if env_id != "nh_envs/Parking-v0":
        kw["disturbance"] = {"kind": "noise", "amplitude": [1.0, 0.2]}
    a = _rollout(_make(env_id, **kw), seed=3)
    b = _rollout(_make(env_id, **kw), seed=3)
    np.testing.assert_array_equal(a, b)
    c = _rollout(_make(env_id, **kw), seed=4)
    assert not np.array_equal(a, c)
    # pickle round trip mid-episode: the copy continues identically
    env = _make(env_id, **kw)
    env.reset(seed=5)
    for _ in range(10):
        env.step(np.array([0.3, -0.2], dtype=np.float32))
    env2 = pickle.loads(pickle.dumps(env))
    for _ in range(10):
        o1, r1, *_ = env.step(np.array([0.5, 0.1], dtype=np.float32))
        o2, r2, *_ = env2.step(np.array([0.5, 0.1], dtype=np.float32))
        np.testing.assert_array_equal(o1, o2)
        assert r1 == r2


def test_unknown_kwargs_and_bad_values_raise_clearly():
    with pytest.raises(TypeError, match="colour"):
        gym.make("nh_envs/Tracking-v0", colour="red")
    with pytest.raises(TypeError, match="colour"):
        gym.make("nh_envs/Parking-v0", colour="red")
    with pytest.raises(ValueError, match="unknown robot preset"):
        gym.make("nh_envs/Tracking-v0", robot="r2d2")
    with pytest.raises(ValueError, match="lemniscat"):
        gym.make("nh_envs/Tracking-v0", reference="lemniscat")
    with pytest.raises(ValueError, match="dt"):
        gym.make("nh_envs/Tracking-v0", dt=-0.1)
    with pytest.raises(ValueError, match="observation"):
        gym.make("nh_envs/Tracking-v0", observation="pixels")
    with pytest.raises(ValueError, match="mismatch"):
        gym.make("nh_envs/Tracking-v0", mismatch={"colour": 1.1})
    with pytest.raises(TypeError, match="epsilon"):
        gym.make("nh_envs/Tracking-v0", epsilon=1e-3)  # rigid plant has no epsilon
    with pytest.raises(ValueError, match="unknown plant"):
        gym.make("nh_envs/Tracking-v0", plant="tank")
    with pytest.raises(ValueError, match="kind"):
        gym.make("nh_envs/Tracking-v0", disturbance="gusts")


def test_actions_clipped_and_non_finite_rejected():
    env = _make("nh_envs/Tracking-v0", observation="measurement")
    env.reset(seed=0)
    names = env.unwrapped.observation_names
    obs, *_ = env.step(np.array([5.0, -7.0]))
    lim = env.unwrapped.true_robot.torque_limit
    assert obs[names.index("torque_R")] == pytest.approx(lim)
    assert obs[names.index("torque_L")] == pytest.approx(-lim)
    for bad in ([math.nan, 0.0], [0.0, math.inf]):
        with pytest.raises(ValueError, match="finite"):
            env.step(np.array(bad))
    with pytest.raises(ValueError, match="2 entries"):
        env.step(np.zeros(3))


def test_reset_options_set_the_state_exactly():
    env = _make("nh_envs/Tracking-v0")
    _, info = env.reset(seed=0, options={"pose": (1.0, -2.0, 0.5), "velocity": (0.3, -0.1)})
    m = info["measurement"]
    assert m["pose"] == pytest.approx((1.0, -2.0, 0.5))
    assert m["velocity"] == pytest.approx((0.3, -0.1))
    assert set(m) >= {"time", "pose", "velocity", "wheel_speeds", "torque", "reference"}
    assert set(m["reference"]) >= {"pose", "velocity", "acceleration", "omega_ddot"}
    with pytest.raises(ValueError, match="unknown key"):
        env.reset(options={"speed": 1.0})


def test_measurement_names_and_info_agree():
    env = _make("nh_envs/Tracking-v0", observation="measurement")
    obs, info = env.reset(seed=1)
    names = env.unwrapped.observation_names
    assert names[: len(MEASUREMENT_NAMES)] == MEASUREMENT_NAMES
    m = info["measurement"]
    assert obs[names.index("x")] == pytest.approx(m["pose"][0], abs=1e-6)
    assert obs[names.index("ref_v")] == pytest.approx(m["reference"]["velocity"][0], abs=1e-6)
    task_env = _make("nh_envs/Tracking-v0")
    tobs, _ = task_env.reset(seed=1)
    assert len(task_env.unwrapped.observation_names) == tobs.shape[0]
    assert "slip_w" not in task_env.unwrapped.observation_names  # privileged: not for agents


def test_numerical_failure_ends_episode_without_nan(monkeypatch):
    env = NonholonomicEnv("tracking", reference="circle", duration=2.0)
    obs0, _ = env.reset(seed=0)
    monkeypatch.setattr(
        env.plant, "advance_scalar", lambda s, *a, **k: (tuple(math.nan for _ in s), {})
    )
    obs, r, term, trunc, info = env.step(np.zeros(2))
    assert term and info["numerical_failure"]
    assert np.all(np.isfinite(obs)) and math.isfinite(r)


def test_truncates_at_duration():
    env = gym.make("nh_envs/Tracking-v0", duration=0.1, dt=0.02)
    env.reset(seed=0)
    flags = [env.step(np.zeros(2))[3] for _ in range(5)]
    assert flags == [False, False, False, False, True]


def test_task_observation_invariant_to_rigid_motion():
    """Rotating and translating robot and reference together leaves the observation fixed."""
    phi, dx, dy = 1.1, 3.0, -2.0
    a = NonholonomicEnv("tracking", reference="circle", radius=1.5, speed=0.5, duration=2.0)
    b = NonholonomicEnv(
        "tracking",
        reference="circle",
        radius=1.5,
        speed=0.5,
        centre=(dx, dy),
        phase=phi,
        duration=2.0,
    )
    pose_a = (1.6, 0.1, math.pi / 2 + 0.2)
    c, s = math.cos(phi), math.sin(phi)
    pose_b = (
        c * pose_a[0] - s * pose_a[1] + dx,
        s * pose_a[0] + c * pose_a[1] + dy,
        pose_a[2] + phi,
    )
    oa, _ = a.reset(seed=0, options={"pose": pose_a, "velocity": (0.2, 0.1)})
    ob, _ = b.reset(seed=0, options={"pose": pose_b, "velocity": (0.2, 0.1)})
    np.testing.assert_allclose(oa, ob, atol=1e-5)
    for _ in range(30):
        oa, ra, *_ = a.step(np.array([0.4, 0.2]))
        ob, rb, *_ = b.step(np.array([0.4, 0.2]))
    np.testing.assert_allclose(oa, ob, atol=1e-4)
    assert ra == pytest.approx(rb, abs=1e-6)


# -- reward: dense, bounded, and not gameable -----------------------------------------------
def kanayama_wheel_pi(info, robot, integ, dt):
    """Kanayama's law (k = 10, 5, 4 scaled) + a wheel-speed PI loop, written here on purpose."""
    m = info["measurement"]
    x, y, th = m["pose"]
    xr, yr, thr = m["reference"]["pose"]
    vr, wr = m["reference"]["velocity"]
    e1 = math.cos(th) * (xr - x) + math.sin(th) * (yr - y)
    e2 = -math.sin(th) * (xr - x) + math.cos(th) * (yr - y)
    e3 = math.atan2(math.sin(thr - th), math.cos(thr - th))
    vc = vr * math.cos(e3) + 2.0 * e1
    wc = wr + 8.0 * vr * e2 + 4.0 * math.sin(e3)
    r, b = robot.wheel_radius, robot.half_track
    err = np.array([(vc + b * wc) / r, (vc - b * wc) / r]) - np.asarray(m["wheel_speeds"])
    integ += err * dt
    tau = 0.5 * err + 2.0 * integ
    return np.clip(tau / robot.torque_limit, -1, 1)


def _episode_return(policy, seed=0):
    env = gym.make("nh_envs/Tracking-v0", reference="lemniscate", duration=15.0)
    obs, info = env.reset(seed=seed)
    robot = env.unwrapped.nominal_robot
    integ = np.zeros(2)
    total, k, done = 0.0, 0, False
    while not done:
        a = policy(info, robot, integ, k)
        obs, r, term, trunc, info = env.step(a)
        assert -0.85 - 1e-9 <= r <= 1.0 + 1e-9
        total += r
        k += 1
        done = term or trunc
    return total


def test_reward_cannot_be_gamed():
    good = _episode_return(lambda i, rb, g, k: kanayama_wheel_pi(i, rb, g, 0.02))
    still = _episode_return(lambda *a: np.zeros(2))
    spin = _episode_return(lambda *a: np.array([0.6, -0.6]))
    circle = _episode_return(lambda *a: np.array([0.35, 0.25]))
    for name, ret in (("still", still), ("spin", spin), ("circle", circle)):
        assert ret < 0.5 * good, (name, ret, good)


def test_reward_keeps_paying_below_a_centimetre():
    from nh_envs.sim.tasks import RewardWeights, tracking_reward

    w = RewardWeights()
    r = [tracking_reward(d, 0.0, (0.0, 0.0), (0.0, 0.0), w, math) for d in (0.01, 0.003, 0.001)]
    assert r[1] - r[0] > 0.04 and r[2] - r[1] > 0.01


# -- vector env ---------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "env_id, kw",
    [
        ("nh_envs/Tracking-v0", {}),
        (
            "nh_envs/Tracking-v0",
            {
                "noise": {"pose": 0.01, "wheel_speeds": 0.1},
                "disturbance": {"kind": "noise", "amplitude": [1.0, 0.3]},
                "observation": "measurement",
            },
        ),
        ("nh_envs/Parking-v0", {}),
        ("nh_envs/PathFollowing-v0", {}),
    ],
)
def test_vector_env_equals_single_envs(env_id, kw):
    n, seed, steps = 3, 11, 120
    kw = {"duration": 1.0, **kw}  # 50 steps: crosses an autoreset
    venv = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", **kw)
    singles = [gym.make(env_id, **kw) for _ in range(n)]
    vo, _ = venv.reset(seed=seed)
    so = [e.reset(seed=seed + i)[0] for i, e in enumerate(singles)]
    np.testing.assert_allclose(vo, np.stack(so), atol=1e-6)
    rng = np.random.default_rng(0)
    auto = [False] * n
    for _ in range(steps):
        act = rng.uniform(-1, 1, (n, 2)).astype(np.float32)
        vo, vr, vt, vtr, vinfo = venv.step(act)
        for i, e in enumerate(singles):
            if auto[i]:
                o, _ = e.reset()
                r, te, tr = 0.0, False, False
            else:
                o, r, te, tr, _ = e.step(act[i])
            auto[i] = te or tr
            np.testing.assert_allclose(vo[i], o, atol=1e-5, rtol=1e-5)
            assert vr[i] == pytest.approx(r, abs=1e-6)
            assert (vt[i], vtr[i]) == (te, tr)
    venv.close()


def test_vector_env_batch_and_errors():
    venv = gym.make_vec("nh_envs/Tracking-v0", num_envs=64, vectorization_mode="vector_entry_point")
    obs, info = venv.reset(seed=0)
    assert obs.shape == (64, venv.single_observation_space.shape[0])
    assert info["measurement"]["pose"].shape == (64, 3)
    with pytest.raises(ValueError, match="shape"):
        venv.step(np.zeros((3, 2)))
    bad = np.zeros((64, 2))
    bad[5, 1] = np.nan
    with pytest.raises(ValueError, match="finite"):
        venv.step(bad)


def test_infeasible_reference_warns():
    with pytest.warns(UserWarning, match="infeasible reference"):
        gym.make("nh_envs/Tracking-v0", reference="lemniscate", scale=1.0, period=3.0)
