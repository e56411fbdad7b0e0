"""Agent observation features (integral, feed-forward), the dead zone and the reward terms."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import nh_envs  # noqa: F401
from agents.training.envs import RewardTerms
from agents.wrappers.features import FEATURE_NAMES, I_MAX, T_LEAK, FeatureWrapper
from agents.wrappers.residual import DEAD_ZONE, ResidualWrapper, dead_zone, wrap_agent_env
from nh_envs.dynamics.rigid import inverse_dynamics

KW = {"reference": "lemniscate", "scale": 1.5, "period": 30.0, "duration": 2.0}


def test_feature_wrapper_appends_the_integral_and_the_feed_forward():
    env = FeatureWrapper(gym.make("nh_envs/Tracking-v0", **KW, init_position=0.3))
    plain = gym.make("nh_envs/Tracking-v0", **KW, init_position=0.3)
    n = plain.observation_space.shape[0]
    assert env.observation_space.shape == (n + len(FEATURE_NAMES),)
    obs, info = env.reset(seed=3)
    obs_p, _ = plain.reset(seed=3)
    np.testing.assert_array_equal(obs[:n], obs_p)
    names = env.unwrapped.measurement_names
    lam, dt = math.exp(-0.02 / T_LEAK), 0.02
    integral = np.zeros(3)
    for _ in range(60):
        z = dict(zip(names, info["measurement_vector"].astype(float)))
        th, dx, dy = z["theta"], z["ref_x"] - z["x"], z["ref_y"] - z["y"]
        e = np.array(
            [
                math.cos(th) * dx + math.sin(th) * dy,
                -math.sin(th) * dx + math.cos(th) * dy,
                math.sin(z["ref_theta"] - th),
            ]
        )
        integral = np.clip(lam * integral + dt * e, -I_MAX, I_MAX)
        np.testing.assert_allclose(obs[n : n + 3], integral / I_MAX, rtol=1e-5, atol=1e-7)
        nom = env.unwrapped.nominal_robot
        ff = inverse_dynamics(z["ref_v"], z["ref_omega"], z["ref_dv"], z["ref_domega"], nom)
        np.testing.assert_allclose(obs[n + 3 :], np.array(ff) / nom.torque_limit, atol=1e-6)
        obs, _, term, trunc, info = env.step(np.array([0.05, 0.02]))
        if term or trunc:
            break
    assert np.abs(integral).max() > 1e-3  # the start offset is integrated
    obs, _ = env.reset(seed=4)  # reset per episode
    assert np.abs(obs[n : n + 3]).max() < 0.02 * 0.5 / I_MAX + 1e-6


def test_integral_is_clipped():
    env = FeatureWrapper(gym.make("nh_envs/Tracking-v0", **{**KW, "duration": 20.0}))
    env.reset(seed=0)
    for _ in range(400):  # stand still: the reference runs away, the error grows
        obs, _, term, trunc, _ = env.step(np.zeros(2))
        if term or trunc:
            break
    n = env.observation_space.shape[0] - len(FEATURE_NAMES)
    assert np.all(np.abs(obs[n : n + 3]) <= 1.0 + 1e-6)


def test_residual_observation_is_task_baseline_action_features():
    env = ResidualWrapper(gym.make("nh_envs/Tracking-v0", **KW), "backstepping", 0.1)
    feat = FeatureWrapper(gym.make("nh_envs/Tracking-v0", **KW))
    obs, info = env.reset(seed=5)
    obs_f, _ = feat.reset(seed=5)
    n = feat.observation_space.shape[0] - len(FEATURE_NAMES)
    assert obs.shape == (n + 2 + len(FEATURE_NAMES),) == env.observation_space.shape
    np.testing.assert_array_equal(obs[:n], obs_f[:n])
    np.testing.assert_array_equal(obs[n : n + 2], info["baseline_action"])
    np.testing.assert_array_equal(obs[n + 2 :], obs_f[n:])
    assert isinstance(wrap_agent_env(gym.make("nh_envs/Tracking-v0"), None, True), FeatureWrapper)
    res = {"baseline": "kinematic_pi", "scale": 0.05, "gains": {}}
    wrapped = wrap_agent_env(gym.make("nh_envs/Tracking-v0"), res)
    assert isinstance(wrapped, ResidualWrapper) and wrapped.scale == 0.05


def test_dead_zone():
    a = np.array([-2.0, -1.0, -DEAD_ZONE, 0.0, 0.5 * DEAD_ZONE, 0.55, 1.0, 3.0])
    d = dead_zone(a)
    np.testing.assert_allclose(d[[0, 1, 6, 7]], [-1, -1, 1, 1])
    np.testing.assert_array_equal(d[2:5], 0.0)
    assert d[5] == pytest.approx((0.55 - DEAD_ZONE) / (1 - DEAD_ZONE))


def test_reward_terms_kernel_and_correction_penalty():
    kw = {**KW, "init_position": 0.5}
    plain = ResidualWrapper(gym.make("nh_envs/Tracking-v0", **kw), "backstepping", 0.1)
    terms = RewardTerms(
        ResidualWrapper(gym.make("nh_envs/Tracking-v0", **kw), "backstepping", 0.1),
        kernel=0.3,
        kernel_sigma=1.0,
        correction=2.0,
    )
    plain.reset(seed=2)
    terms.reset(seed=2)
    for a in ([0.5, -0.5], [0.05, 0.0], [1.0, 1.0]):
        _, r, *_, info = plain.step(np.array(a))
        _, rt, *_, info_t = terms.step(np.array(a))
        c = info_t["residual_action"]
        want = r + 0.3 * math.exp(-(info["position_error"] ** 2)) - 2.0 * float(c @ c)
        assert rt == pytest.approx(want, abs=1e-9)


def test_short_training_on_the_features_improves_the_reward(tmp_path):
    """A few thousand seeded PPO steps on the feature observation (with the broad kernel)
    raise the env's own mean reward over the untrained policy on held-out seeds."""
    pytest.importorskip("stable_baselines3")
    import torch
    from stable_baselines3.common.utils import set_random_seed

    from agents.training.algorithms import build_model
    from agents.training.config import AgentConfig
    from agents.training.envs import make_training_venv

    torch.set_num_threads(1)
    kw = {"reference": "circle", "radius": 1.0, "speed": 0.3, "duration": 3.0}
    cfg = AgentConfig.from_dict(
        {
            "algo": "ppo",
            "timesteps": 6144,
            "n_envs": 4,
            "features": True,
            "reward_shaping": {"kernel": 0.5},
            "normalize": {"enabled": True, "norm_obs": True, "norm_reward": True},
            "hyperparams": {
                "n_steps": 256,
                "batch_size": 256,
                "n_epochs": 10,
                "learning_rate": 1e-3,
                "policy_kwargs": {"net_arch": [32, 32], "log_std_init": -0.5},
            },
        }
    )
    set_random_seed(0)
    venv = make_training_venv("nh_envs/Tracking-v0", kw, cfg, 0.99)
    model = build_model(cfg, venv, 0, None)

    def mean_reward() -> float:
        total = 0.0
        for seed in (1_000_000, 1_000_001, 1_000_002):  # held out (training: seeds 0-3)
            env = FeatureWrapper(gym.make("nh_envs/Tracking-v0", **kw))
            obs, _ = env.reset(seed=seed)
            done = False
            while not done:
                a, _ = model.predict(venv.normalize_obs(obs), deterministic=True)
                obs, r, term, trunc, _ = env.step(a)
                total += r
                done = term or trunc
        return total / 3

    before = mean_reward()
    model.learn(cfg.timesteps)
    venv.training = False
    after = mean_reward()
    assert after > before + 1.0, (before, after)


def test_a_pure_feature_agent_trains_evaluates_and_loads_with_its_features(tmp_path):
    """``features: true`` end to end through ``agents.train``: the periodic and the final
    evaluation run on the feature observation, and ``agents.load`` re-applies the wrapper."""
    pytest.importorskip("stable_baselines3")
    yaml = pytest.importorskip("yaml")
    import agents
    from nh_envs.evaluation import evaluate

    cfg = {
        "algo": "ppo",
        "timesteps": 512,
        "n_envs": 2,
        "vec_env": "dummy",
        "features": True,
        "env_kwargs": {"duration": 1.0},
        "hyperparams": {"n_steps": 128, "batch_size": 128, "n_epochs": 1},
        "eval": {"freq": 256, "episodes": 1},
        "checkpoint_freq": 0,
    }
    (tmp_path / "c.yaml").write_text(yaml.safe_dump(cfg))
    out = agents.train(
        "ppo", config=str(tmp_path / "c.yaml"), out=str(tmp_path / "run"), progress_bar=False
    )
    policy = agents.load(out)
    env = policy.wrap_env(gym.make("nh_envs/Tracking-v0", duration=1.0))
    assert isinstance(env, FeatureWrapper)
    res = evaluate(policy, "nh_envs/Tracking-v0", {"duration": 1.0}, episodes=1)
    assert res.episodes[0].status in ("ok", "failed")
