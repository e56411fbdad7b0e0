"""Agents: short seeded trainings, save/load round trip, load errors, residual wrapper, shipped."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import yaml

import nh_envs  # noqa: F401

pytest.importorskip("stable_baselines3")
pytest.importorskip("torch")

import agents  # noqa: E402
from agents.files.load import AgentLoadError, load  # noqa: E402
from agents.training.cli import main_train, parse_train_args  # noqa: E402
from agents.training.config import AgentConfig, TrainArgs, load_config  # noqa: E402
from agents.training.trainer import train  # noqa: E402
from agents.wrappers.residual import ResidualWrapper  # noqa: E402

ENV_ID = "nh_envs/Tracking-v0"
ENV_KW = {"duration": 1.0, "reference": "circle"}
HYPER = {
    "ppo": {
        "n_steps": 64,
        "batch_size": 64,
        "n_epochs": 2,
        "learning_rate": "lin_3e-4",
        "policy_kwargs": {"net_arch": [16, 16], "log_std_init": -0.5},
    },
    "sac": {
        "learning_starts": 64,
        "batch_size": 32,
        "buffer_size": 1000,
        "train_freq": 1,
        "gradient_steps": 1,
        "policy_kwargs": {"net_arch": [16, 16]},
    },
    "td3": {
        "learning_starts": 64,
        "batch_size": 32,
        "buffer_size": 1000,
        "train_freq": 1,
        "gradient_steps": 1,
        "action_noise": {"sigma": 0.1},
        "policy_kwargs": {"net_arch": [16, 16]},
    },
}


def _config(tmp_path: Path, algo: str, **extra) -> Path:
    cfg = {
        "algo": algo,
        "timesteps": 256,
        "n_envs": 2,
        "env_kwargs": {"randomize": {"payload": [1.0, 1.3], "reference": ["circle", "line"]}},
        "hyperparams": HYPER[algo],
        "eval": {"freq": 128, "episodes": 1, "scenarios": {"heldout": {}}},
        "checkpoint_freq": 128,
        **extra,
    }
    p = tmp_path / f"{algo}.yaml"
    p.write_text(yaml.safe_dump(cfg))
    return p


def _train(tmp_path: Path, algo: str, out: str, seed: int = 0, **extra) -> Path:
    cfg = _config(tmp_path, algo, **extra)
    return train(
        TrainArgs(
            algo=algo,
            env="nh_envs/Tracking-v0",
            env_kwargs=ENV_KW,
            config=str(cfg),
            seed=seed,
            out=str(tmp_path / out),
            progress_bar=False,
        )
    )


def _params(out: Path) -> list[np.ndarray]:
    pol = load(out).model
    return [p.detach().numpy().copy() for p in pol.parameters()]


@pytest.mark.parametrize("algo", ["ppo", "sac", "td3"])
def test_short_seeded_run_is_deterministic(tmp_path, algo):
    a = _train(tmp_path, algo, "a")
    b = _train(tmp_path, algo, "b")
    pa, pb = _params(a), _params(b)
    assert len(pa) == len(pb) > 0
    for x, y in zip(pa, pb):
        np.testing.assert_array_equal(x, y)
    card = json.loads((a / "card.json").read_text())
    assert card["algo"] == algo and card["seed"] == 0 and card["timesteps"] >= 256
    assert card["randomize"]["payload"] == [1.0, 1.3]
    assert set(card["final_eval"]["heldout"]) >= {"rmse_pos_ss", "torque_rate", "failed"}
    assert len(card["eval_history"]) >= 2  # the periodic one at 128 steps and the final one
    for f in ("model.safetensors", "obs_normalization.npz", "learning_curve.png"):
        assert (a / f).is_file()
    assert not (a / "model.zip").exists() and not (a / "vecnormalize.pkl").exists()
    assert card["format"] == 2 and set(card["files"]) == {
        "model.safetensors",
        "obs_normalization.npz",
    }
    assert list((a / "checkpoints").glob("model_*_steps.zip"))
    if algo == "ppo":  # a different seed gives a different model
        c = _train(tmp_path, algo, "c", seed=1)
        assert any(not np.array_equal(x, y) for x, y in zip(pa, _params(c)))


def test_save_load_predict_round_trip(tmp_path, monkeypatch):
    import agents.training.trainer

    env = gym.make("nh_envs/Tracking-v0", **ENV_KW)
    obs, _ = env.reset(seed=5)
    batch = np.stack([obs, obs * 0.5])
    expected = {}
    save = agents.training.trainer._save

    def spy(model, venv, cfg, out):  # the trained model as it is in memory, before saving
        expected["a"] = model.predict(venv.normalize_obs(batch), deterministic=True)[0]
        return save(model, venv, cfg, out)

    monkeypatch.setattr(agents.training.trainer, "_save", spy)
    out = _train(tmp_path, "ppo", "rt")
    pol = agents.load(out)
    assert pol.observation_mode == "task" and pol.tasks == ("tracking",)
    assert pol.wrap_env("env") == "env"  # not residual: the env as is
    got, state = pol.predict(batch, state=None, episode_start=np.ones(2, bool))
    np.testing.assert_array_equal(got, expected["a"])
    assert state is None
    single, _ = pol.predict(obs)
    assert single.shape == (2,)
    # it plugs into the evaluation harness by path
    from nh_envs.bench import evaluate

    res = evaluate(str(out), "nh_envs/Tracking-v0", ENV_KW, episodes=2, seed=1_000_000)
    assert [e.status for e in res.episodes] in (
        ["ok", "ok"],
        ["ok", "failed"],
        ["failed", "ok"],
        ["failed", "failed"],
    )


def test_load_errors_name_the_file_and_the_problem(tmp_path):
    out = _train(tmp_path, "ppo", "err")
    with pytest.raises(AgentLoadError, match="no such agent directory"):
        load(tmp_path / "nowhere")
    card = out / "card.json"
    good = card.read_text()
    card.write_text("{not json")
    with pytest.raises(AgentLoadError, match=r"card\.json: corrupt"):
        load(out)
    bad = json.loads(good)
    bad["format"] = 999
    card.write_text(json.dumps(bad))
    with pytest.raises(AgentLoadError, match="card format 999"):
        load(out)
    bad = json.loads(good)
    bad["versions"]["stable_baselines3"] = "1.8.0"
    card.write_text(json.dumps(bad))
    with pytest.raises(AgentLoadError, match="stable-baselines3 1.8.0"):
        load(out)
    card.write_text(good)
    # in this order: the model is read first, so its errors show with the statistics missing
    for name, junk in (
        ("obs_normalization.npz", b"garbage"),
        ("model.safetensors", b"not safetensors"),
    ):
        (out / name).write_bytes(junk)
        with pytest.raises(AgentLoadError, match=re.escape(name) + ": corrupt"):
            load(out)
        (out / name).unlink()
        with pytest.raises(AgentLoadError, match=re.escape(name) + ": missing"):
            load(out)


def test_config_and_cli_errors(tmp_path):
    with pytest.raises(TypeError, match="unknown key.*'learning'"):
        AgentConfig.from_dict({"learning": 1})
    p = tmp_path / "x.yaml"
    p.write_text("algo: sac\n")
    with pytest.raises(ValueError, match="for algo 'sac'"):
        load_config(p, "ppo", "tracking")
    with pytest.raises(FileNotFoundError, match="no such file"):
        load_config(tmp_path / "missing.yaml", "ppo", "tracking")
    with pytest.raises(SystemExit):
        parse_train_args(["--algo", "ppo", "--env-kwargs", "{bad"])
    with pytest.raises(SystemExit):
        parse_train_args(["--algo", "a2c"])
    args = parse_train_args(["--algo", "ppo", "--seed", "3", "--env-kwargs", '{"duration": 2}'])
    assert args.seed == 3 and args.env_kwargs == {"duration": 2}
    assert args.argv == ("--algo", "ppo", "--seed", "3", "--env-kwargs", '{"duration": 2}')
    for algo, task in (
        ("ppo", "tracking"),
        ("ppo", "parking"),
        ("sac", "tracking"),
        ("td3", "tracking"),
    ):
        assert load_config(None, algo, task).algo == algo  # the shipped configs parse


def test_cli_trains_and_records_the_command(tmp_path):
    cfg = _config(tmp_path, "ppo")
    out = tmp_path / "cli"
    argv = [
        "--algo",
        "ppo",
        "--config",
        str(cfg),
        "--env-kwargs",
        json.dumps(ENV_KW),
        "--timesteps",
        "128",
        "--eval-freq",
        "0",
        "--checkpoint-freq",
        "0",
        "--out",
        str(out),
        "--no-progress",
    ]
    assert main_train(argv) == 0
    card = json.loads((out / "card.json").read_text())
    assert card["command"].startswith("nh-envs train --algo ppo --config")
    assert card["timesteps"] == 128
    assert not (out / "checkpoints").exists()


def _residual_vs_baseline(
    kw, steps=150, baseline="backstepping", correction=None, env_id=ENV_ID, envelope=None
):
    """The residual env under ``correction`` (default: a ≡ 0) against the baseline alone."""
    from baselines.base import make_baseline

    env = ResidualWrapper(gym.make(env_id, **kw), baseline, scale=0.3, envelope=envelope)
    ref = gym.make(env_id, observation="measurement", **kw)
    base = make_baseline(baseline, ref)
    obs_r, info_r = env.reset(seed=7)
    obs_b, info_b = ref.reset(seed=7)
    start = np.ones(1, bool)
    for _ in range(steps):
        a_b, _ = base.predict(obs_b[None], episode_start=start)
        start = np.zeros(1, bool)
        np.testing.assert_array_equal(info_r["baseline_action"], a_b[0])
        a_r = np.zeros(2) if correction is None else correction(obs_r)
        obs_r, _, t1, tr1, info_r = env.step(a_r)
        obs_b, _, t2, tr2, info_b = ref.step(a_b[0])
        np.testing.assert_array_equal(info_r["measurement_vector"], info_b["measurement_vector"])
        assert (t1, tr1) == (t2, tr2)
        if t1 or tr1:
            break
    return env


@pytest.mark.parametrize("baseline", ["backstepping", "kinematic_pi"])
def test_residual_with_zero_correction_is_the_baseline(baseline):
    env = _residual_vs_baseline({"reference": "circle", "mismatch": {"mass": 1.4}}, 150, baseline)
    # a correction inside the dead zone applies nothing either
    _residual_vs_baseline(
        {"reference": "lemniscate"}, 100, baseline, lambda o: np.array([0.09, -0.09])
    )
    _residual_vs_baseline(
        {
            "randomize": {
                "payload": [1.0, 1.5],
                "wheel_radius": [0.9, 1.1],
                "reference": ["random_spline", "circle"],
            }
        },
        150,
        baseline,
    )
    # a correction moves the torque by at most scale · τ_max per wheel
    env.reset(seed=1)
    base = env._base_action.copy()
    _, _, _, _, info = env.step(np.array([1.0, -1.0]))
    applied = np.asarray(info["measurement"]["torque"]) / env.unwrapped.true_robot.torque_limit
    np.testing.assert_allclose(applied, np.clip(base + [0.3, -0.3], -1, 1), atol=1e-6)
    with pytest.raises(ValueError, match="scale"):
        ResidualWrapper(gym.make("nh_envs/Tracking-v0"), scale=-1)
    with pytest.raises(ValueError, match="'task' observation"):
        ResidualWrapper(gym.make("nh_envs/Tracking-v0", observation="measurement"))


def test_residual_agent_trains_loads_and_wraps(tmp_path):
    from agents.wrappers.residual import trained_envelope

    out = _train(tmp_path, "ppo", "res", residual={"baseline": "backstepping", "scale": 0.2})
    pol = load(out)
    home = trained_envelope(gym.make("nh_envs/Tracking-v0"))  # the training envs' robot and dt
    assert pol.residual == {
        "baseline": "backstepping",
        "scale": 0.2,
        "gains": {},
        "envelope": home,
    }
    wrapped = pol.wrap_env(gym.make("nh_envs/Tracking-v0", **ENV_KW))
    assert isinstance(wrapped, ResidualWrapper) and wrapped.scale == 0.2 and wrapped.active
    assert pol.model.observation_space.shape == wrapped.observation_space.shape
    # on another robot (a paper env's) the loaded agent applies no correction
    paper = pol.wrap_env(gym.make("nh_envs/FierroLewis1997Vertical-v0"))
    assert isinstance(paper, ResidualWrapper) and not paper.active


@pytest.mark.parametrize(
    "env_id, kw",
    [
        ("nh_envs/FierroLewis1997Vertical-v0", {}),  # another robot and dt
        ("nh_envs/DongXu2001-v0", {}),
        (ENV_ID, {"reference": "circle", "robot": "pioneer_p3at"}),  # another robot
        (ENV_ID, {"reference": "circle", "dt": 0.01}),  # another step
    ],
)
def test_residual_off_its_envelope_is_its_baseline_whatever_it_outputs(env_id, kw):
    from agents.wrappers.residual import in_envelope, trained_envelope

    home = trained_envelope(gym.make(ENV_ID))
    assert not in_envelope(gym.make(env_id, **kw), home)
    env = _residual_vs_baseline(kw, 150, "backstepping", lambda o: np.ones(2), env_id, home)
    assert not env.active
    _, info = env.reset(seed=0)
    assert info["residual_active"] is False
    info = env.step(np.array([1.0, -1.0]))[4]
    assert not np.any(info["residual_action"]) and info["residual_active"] is False
    # in the envelope, a payload the nominal model does not know: the correction is applied
    inside = ResidualWrapper(gym.make(ENV_ID, mismatch={"mass": 1.5}), scale=0.3, envelope=home)
    inside.reset(seed=0)
    inside.step(np.zeros(2))
    info = inside.step(np.array([1.0, -1.0]))[4]
    assert inside.active and info["residual_active"] and np.any(info["residual_action"])


@pytest.mark.parametrize(
    "envelope, match",
    [
        ({"robot": {"mass": 10.0}}, "needs 'robot' and 'dt'"),
        ({"robot": {"mass": 10.0}, "dt": 0.05}, "envelope.robot"),
        ({"robot": {"mas": 10.0}, "dt": 0.05}, "unknown key"),
        ("robot", "must be a dict"),
        (None, None),
    ],
)
def test_residual_envelope_is_validated(envelope, match):
    from agents.wrappers.residual import trained_envelope

    if envelope is None:  # a good one, with a bad dt
        envelope = {**trained_envelope(gym.make(ENV_ID)), "dt": -1.0}
        match = "envelope.dt"
    with pytest.raises((TypeError, ValueError), match=match):
        ResidualWrapper(gym.make(ENV_ID), envelope=envelope)


@pytest.mark.parametrize("baseline", ["backstepping", "kinematic_pi"])
def test_untrained_residual_agent_is_its_baseline(baseline):
    """The trainer zeroes the policy mean's output layer: at initialisation the residual
    agent's deterministic correction is exactly zero, so it reproduces its baseline."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv

    from agents.wrappers.residual import zero_action_mean

    kw = {"reference": "lemniscate", "mismatch": {"mass": 1.5, "inertia": 1.5}}
    venv = DummyVecEnv(
        [lambda: ResidualWrapper(gym.make("nh_envs/Tracking-v0", **kw), baseline, 0.1)]
    )
    model = PPO("MlpPolicy", venv, seed=0, device="cpu", policy_kwargs={"net_arch": [16]})
    zero_action_mean(model)

    def correction(obs):
        return model.predict(obs[None], deterministic=True)[0][0]

    _residual_vs_baseline(kw, 200, baseline, correction)


def test_imports_stay_light():
    code = (
        "import sys, nh_envs, baselines, agents; "
        "bad = [m for m in ('torch', 'stable_baselines3', 'pymunk') if m in sys.modules]; "
        "print(bad); sys.exit(1 if bad else 0)"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr


SEEDED_AGENTS = (
    "ppo_tracking",
    "ppo_tracking_features",
    "residual_backstepping",
    "residual_kinematic_pi",
    "sac_tracking",
)


@pytest.mark.parametrize("name", SEEDED_AGENTS)
def test_shipped_agent_reproduces_its_card(name):
    """Loaded with agents.load, the shipped agent reaches its card's final_eval (within 10 %
    or 0.05 mm) on the card's evaluation scenarios and seeds."""
    from agents.training.config import AgentConfig
    from agents.training.evaluation import evaluate_scenarios

    if name not in agents.shipped():
        pytest.skip(f"{name} is not shipped")
    pol = agents.load(name)
    card = pol.card
    cfg = AgentConfig.from_dict(card["config"])
    got = evaluate_scenarios(pol, card["env_id"], card["env_kwargs"], cfg.eval)
    for sc, row in card["final_eval"].items():
        want, have = row["rmse_pos_ss"], got[sc]["rmse_pos_ss"]
        assert have == pytest.approx(want, rel=0.1, abs=5e-5), (sc, have, want)
        assert got[sc]["failed"] <= row["failed"]
    assert card["seeds"] and card["shipped_seed"] in [int(s) for s in card["seeds"]]


def test_shipped_agents_load_and_run_the_smoke_suite():
    ships = agents.shipped()
    if not ships:
        pytest.skip("no shipped agents in agents/pretrained yet")
    from nh_envs.bench import evaluate
    from nh_envs.bench.suites import get_suite

    smoke = get_suite("smoke")
    for name, path in ships.items():
        pol = agents.load(name)
        assert pol.path == path and pol.observation_mode == "task"
        ran = 0
        for sc in smoke:
            if nh_envs.ENV_IDS[sc.env_id]["task"] not in pol.tasks:
                continue
            res = evaluate(
                name, sc.env_id, sc.env_kwargs, episodes=1, seed=sc.seeds[0], keep_series=False
            )
            assert [e.status for e in res.episodes] in (["ok"], ["failed"]), res.episodes
            assert np.isfinite(res.episodes[0].metrics["rmse_pos"])
            ran += 1
        assert ran >= 1, f"{name}: no smoke scenario runs its task(s) {pol.tasks}"


def test_reward_shaping_is_potential_based():
    from agents.training.envs import DistanceShaping

    plain = gym.make("nh_envs/Parking-v0", duration=1.0)
    shaped = DistanceShaping(gym.make("nh_envs/Parking-v0", duration=1.0), 2.0, 0.9)
    _, i0 = plain.reset(seed=4)
    _, j0 = shaped.reset(seed=4)
    prev = i0["position_error"]
    for _ in range(20):
        a = np.array([0.4, 0.1])
        _, r, *_, info = plain.step(a)
        _, rs, term, _, infos = shaped.step(a)
        rho = info["position_error"]
        assert rs == pytest.approx(r + 0.9 * (-2.0 * rho) - (-2.0 * prev), abs=1e-9)
        prev = rho
    with pytest.raises(TypeError, match="reward_shaping got unknown"):
        AgentConfig.from_dict({"reward_shaping": {"heading": 1.0}})


def test_invalid_arguments_name_the_class_and_field(tmp_path):
    from agents.training.config import EvalConfig, NormalizeConfig, ResidualConfig

    cases = [
        (lambda: AgentConfig(timesteps=0), ValueError, r"AgentConfig\.timesteps"),
        (lambda: AgentConfig(algo="a2c"), ValueError, r"AgentConfig\.algo"),
        (lambda: AgentConfig(n_envs=2.0), TypeError, r"AgentConfig\.n_envs"),
        (lambda: AgentConfig(checkpoint_freq=-1), ValueError, r"AgentConfig\.checkpoint_freq"),
        (lambda: EvalConfig(seed=5), ValueError, r"EvalConfig\.seed"),
        (lambda: EvalConfig(episodes=0), ValueError, r"EvalConfig\.episodes"),
        (lambda: EvalConfig(scenarios={}), ValueError, r"EvalConfig\.scenarios"),
        (lambda: EvalConfig(baselines="backstepping"), TypeError, r"EvalConfig\.baselines"),
        (lambda: NormalizeConfig(clip_obs=0.0), ValueError, r"NormalizeConfig\.clip_obs"),
        (lambda: NormalizeConfig(enabled="yes"), TypeError, r"NormalizeConfig\.enabled"),
        (lambda: ResidualConfig(scale=3.0), ValueError, r"ResidualConfig\.scale"),
        (lambda: TrainArgs(algo="a2c"), ValueError, r"TrainArgs\.algo"),
        (lambda: TrainArgs(algo="ppo", seed=-1), ValueError, r"TrainArgs\.seed"),
        (lambda: TrainArgs(algo="ppo", env_kwargs=[1]), TypeError, r"TrainArgs\.env_kwargs"),
        (lambda: TrainArgs(algo="ppo", timesteps=0), ValueError, r"TrainArgs\.timesteps"),
        (lambda: TrainArgs(algo="ppo", residual_scale=-0.1), ValueError, "residual_scale"),
        (
            lambda: AgentConfig.from_dict({"eval": {"frequency": 1}}, where="config x.yaml"),
            TypeError,
            r"config x\.yaml\.eval got unknown key\(s\) \['frequency'\]",
        ),
        (
            lambda: AgentConfig.from_dict({"normalize": {"clip": 1}}),
            TypeError,
            r"config\.normalize got unknown",
        ),
    ]
    for make, exc, match in cases:
        with pytest.raises(exc, match=match):
            make()
    p = tmp_path / "bad.yaml"
    p.write_text("algo: ppo\nresidual: {baseline: backstepping, scaling: 0.1}\n")
    with pytest.raises(TypeError, match=r"bad\.yaml\.residual got unknown"):
        load_config(p, "ppo", "tracking")


@pytest.mark.parametrize("name", ["ppo_tracking", "sac_tracking", "residual_backstepping"])
def test_the_fast_predict_is_sb3s_predict(name):
    """AgentPolicy's action path (no per-call set_training_mode; for PPO's deterministic action,
    the Gaussian's mean without building the distribution) gives SB3's predict bit for bit,
    single and batched, deterministic and sampled (same torch seed); a network in training mode
    takes SB3's own path."""
    import torch

    from agents.files.load import _policy_action

    if name not in agents.shipped():
        pytest.skip(f"{name} is not shipped")
    m = agents.load(name).model
    obs = np.random.default_rng(0).normal(size=(64, *m.observation_space.shape)) * 3
    obs = obs.astype(np.float32)
    for det in (True, False):
        for x in (obs[0], obs[5], obs):
            torch.manual_seed(1)
            want = m.predict(x, deterministic=det)[0]
            torch.manual_seed(1)
            have = _policy_action(m, x, det)
            assert have.shape == want.shape and have.dtype == want.dtype
            assert np.array_equal(have, want), (det, x.shape)
    m.set_training_mode(True)
    assert m.training
    torch.manual_seed(2)
    have = _policy_action(m, obs, False)
    assert not m.training  # SB3's predict put it in eval mode, as before
    torch.manual_seed(2)
    assert np.array_equal(have, m.predict(obs, deterministic=False)[0])
