"""agents.NativeVecEnv (the native vector env as an SB3 VecEnv) == SB3's DummyVecEnv of
Monitor-wrapped single envs; the training venv factory's choice of vec env; TensorBoard."""

from __future__ import annotations

import dataclasses
from importlib.util import find_spec

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")
pytest.importorskip("torch")

from stable_baselines3.common.monitor import Monitor  # noqa: E402
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize  # noqa: E402

import agents  # noqa: E402
from agents.training.config import AgentConfig, ResidualConfig, TrainArgs, resolve_run  # noqa: E402
from agents.training.envs import make_env_fn, make_training_venv, monitor_rows  # noqa: E402
from agents.wrappers.vec_env import NativeVecEnv  # noqa: E402

RANDOMIZE = {
    "payload": [0.9, 1.5],
    "reference": ["circle", "random_spline"],
    "plant": ["rigid", "flexible"],
}


def _pair(env_id, n, seed, kw, shaping=None):
    """(DummyVecEnv as agents.training.envs builds it, NativeVecEnv), both seeded ``seed``."""
    gamma = 0.99
    dist = {"distance": shaping} if shaping else None
    dummy = DummyVecEnv([make_env_fn(env_id, kw, None, dist, gamma) for _ in range(n)])
    native = NativeVecEnv(env_id, n, **kw, shaping=(shaping, gamma) if shaping else None)
    dummy.seed(seed)
    native.seed(seed)
    return dummy, native


def _compare(dummy, native, steps, exact, actions=None):
    """Step both on the same random actions; returns the counts of (truncations, terminations)."""
    close = (
        np.testing.assert_array_equal
        if exact
        else lambda a, b: np.testing.assert_allclose(a, b, rtol=1e-5, atol=1e-5)
    )
    n = native.num_envs
    close(native.reset(), dummy.reset())
    for a, b in zip(native.reset_infos, dummy.reset_infos):
        assert set(a) == set(b)
    rng = np.random.default_rng(3)
    counts = [0, 0]
    for _ in range(steps):
        act = actions(rng, n) if actions else rng.uniform(-1, 1, (n, 2)).astype(np.float32)
        do, dr, dd, di = dummy.step(act)
        no, nr, nd, ni = native.step(act)
        assert nr.dtype == dr.dtype and no.dtype == do.dtype
        close(no, do)
        close(nr, dr)
        np.testing.assert_array_equal(nd, dd)
        for a, b in zip(ni, di):
            assert set(a) == set(b)
            assert a["TimeLimit.truncated"] == b["TimeLimit.truncated"]
            assert a["numerical_failure"] == b["numerical_failure"]
            close(a["position_error"], b["position_error"])
            if "terminal_observation" in b:
                close(a["terminal_observation"], b["terminal_observation"])
                assert a["episode"]["l"] == b["episode"]["l"]
                close(a["episode"]["r"], b["episode"]["r"])
                counts[0 if b["TimeLimit.truncated"] else 1] += 1
    return counts


@pytest.mark.parametrize(
    "env_id, kw",
    [
        ("nh_envs/Tracking-v0", {"duration": 0.5}),  # truncations, all rows together
        ("nh_envs/Tracking-v0", {"duration": 1.0, "max_error": 0.2, "plant": "flexible"}),
        (  # desynchronized resets under noise: the other rows' generators are not drawn
            "nh_envs/Tracking-v0",
            {
                "duration": 1.0,
                "max_error": 0.2,
                "noise": {"pose": 0.01, "wheel_speeds": 0.1},
                "disturbance": {"kind": "noise", "amplitude": [1.0, 0.3]},
                "observation": "measurement",
            },
        ),
        ("nh_envs/PathFollowing-v0", {"duration": 0.6}),  # the task's memory (arclength)
        ("nh_envs/Parking-v0", {"duration": 0.4}),
        pytest.param(  # not the default for pymunk, but it works
            "nh_envs/ParkingObstacles-v0",
            {"duration": 0.4},
            marks=pytest.mark.skipif(not find_spec("pymunk"), reason="needs pymunk"),
        ),
    ],
)
def test_batched_native_vec_env_equals_dummy_vec_env(env_id, kw):
    dummy, native = _pair(env_id, 3, 5, kw)
    assert not native.looped
    trunc, term = _compare(dummy, native, 90, exact=False)
    assert trunc > 0
    if "max_error" in kw:
        assert term > 0  # the max_error cases end episodes by termination too
    # the Monitor's statistics, per sub-env
    for name in ("get_episode_lengths", "get_total_steps"):
        assert native.env_method(name) == dummy.env_method(name)
    np.testing.assert_allclose(
        np.concatenate(native.env_method("get_episode_rewards")),
        np.concatenate(dummy.env_method("get_episode_rewards")),
        rtol=1e-5,
    )


def test_looped_native_vec_env_equals_dummy_vec_env_exactly():
    kw = {"duration": 0.6, "max_error": 0.25, "randomize": RANDOMIZE}
    dummy, native = _pair("nh_envs/Tracking-v0", 3, 2, kw)
    assert native.looped
    trunc, term = _compare(dummy, native, 100, exact=True)
    assert trunc > 0 and term > 0
    assert native.get_attr("randomize", 0) == dummy.get_attr("randomize", 0)
    assert native.env_method("get_episode_rewards") == dummy.env_method("get_episode_rewards")


@pytest.mark.parametrize("randomize", [None, RANDOMIZE])
def test_distance_shaping_is_applied_batched(randomize):
    kw = {"duration": 0.4, "max_error": 0.15 if randomize is None else 0.28, "randomize": randomize}
    dummy, native = _pair("nh_envs/Tracking-v0", 2, 9, kw, shaping=10.0)
    trunc, term = _compare(dummy, native, 70, exact=randomize is not None)
    assert trunc > 0 and term > 0


def test_under_vec_normalize():
    kw = {"duration": 0.6, "max_error": 0.15}
    dummy, native = _pair("nh_envs/Tracking-v0", 4, 1, kw)
    trunc, term = _compare(VecNormalize(dummy), VecNormalize(native), 60, exact=False)
    assert trunc > 0 and term > 0


def test_seeding_convention():
    """Sub-env i gets seed + i, whether seeded by seed(), the constructor or SB3's model; a
    reset without a seed continues each sub-env's generator, as DummyVecEnv's envs do."""
    kw = {"duration": 0.3}
    native = NativeVecEnv("nh_envs/Tracking-v0", 3, seed=4, **kw)
    dummy = DummyVecEnv([make_env_fn("nh_envs/Tracking-v0", kw, None) for _ in range(3)])
    assert dummy.seed(4) == [4, 5, 6]
    np.testing.assert_allclose(native.reset(), dummy.reset(), atol=1e-6)
    np.testing.assert_allclose(native.reset(), dummy.reset(), atol=1e-6)  # unseeded: continues
    assert native.seed(7) == [7, 8, 9]
    first = native.reset()
    single = [make_env_fn("nh_envs/Tracking-v0", kw, None)() for _ in range(3)]
    np.testing.assert_allclose(
        first, np.stack([e.reset(seed=7 + i)[0] for i, e in enumerate(single)]), atol=1e-6
    )
    # the seeded draws themselves are exactly a single env's
    for i, e in enumerate(single):
        assert native.native._episodes[i].pose == e.unwrapped._episode.pose


def test_same_ppo_model_as_dummy_vec_env_in_looped_mode():
    """A short PPO run through the adapter trains the same network as through DummyVecEnv."""
    from stable_baselines3 import PPO

    kw = {"duration": 0.5, "randomize": RANDOMIZE}
    params = []
    for venv in _pair("nh_envs/Tracking-v0", 2, 0, kw, shaping=5.0):
        model = PPO(
            "MlpPolicy",
            VecNormalize(venv),
            n_steps=64,
            batch_size=64,
            n_epochs=2,
            policy_kwargs={"net_arch": [8]},
            seed=0,
            device="cpu",
        )
        model.learn(256)
        params.append([p.detach().numpy().copy() for p in model.policy.parameters()])
    for a, b in zip(*params):
        np.testing.assert_array_equal(a, b)


def test_errors_and_the_interface():
    native = NativeVecEnv("nh_envs/Tracking-v0", 2, duration=0.2)
    assert native.env_is_wrapped(Monitor) == [True, True]
    assert native.get_attr("observation_names")[0][-1] == "prev_action_L"
    with pytest.raises(NotImplementedError, match="does not render"):
        native.render()
    with pytest.raises(NotImplementedError, match="shares one model"):
        native.set_attr("foo", 1)
    with pytest.raises(NotImplementedError, match="per-robot"):
        native.env_method("reset")
    with pytest.raises(RuntimeError, match="reset"):
        native.step(np.zeros((2, 2)))
    with pytest.raises(TypeError, match="nh_envs id"):
        NativeVecEnv("Pendulum-v1", 2)
    looped = NativeVecEnv("nh_envs/Tracking-v0", 2, duration=0.2, randomize={"payload": [1, 2]})
    looped.set_attr("foo", 3, indices=[1])
    assert looped.get_attr("foo", indices=[1]) == [3]
    assert agents.NativeVecEnv is NativeVecEnv


# -- the training venv factory --------------------------------------------------------------
def _cfg(**kw):
    return AgentConfig(n_envs=2, **kw)


def test_training_venv_choice():
    # PathFollowing has no shipped config: the defaults
    args = TrainArgs(algo="ppo", env="nh_envs/PathFollowing-v0", env_kwargs={"duration": 0.5})
    assert resolve_run(args)[0].vec_env == "dummy"  # 8 envs: DummyVecEnv is the faster there
    args = dataclasses.replace(args, n_envs=64)
    cfg, kw, _ = resolve_run(args)
    assert cfg.vec_env == "native"  # rigid/flexible from 32 envs on: the faster adapter
    pym = TrainArgs(algo="ppo", env="nh_envs/ParkingObstacles-v0")
    assert resolve_run(pym)[0].vec_env == "dummy"  # the pymunk plant keeps DummyVecEnv
    res = resolve_run(dataclasses.replace(args, residual="backstepping"))[0]
    assert res.vec_env == "dummy"  # the residual wrapper runs per env
    venv = make_training_venv(
        "nh_envs/PathFollowing-v0", kw, dataclasses.replace(cfg, n_envs=2), 0.99
    )
    assert isinstance(venv.venv, NativeVecEnv)
    venv.reset()
    for _ in range(30):
        venv.step(np.zeros((2, 2), np.float32))
    assert len(monitor_rows(venv)) == 2
    with pytest.raises(ValueError, match="vec_env"):
        AgentConfig(vec_env="subproc")
    with pytest.raises(ValueError, match="residual"):
        AgentConfig(vec_env="native", residual=ResidualConfig())


def test_shipped_configs_keep_dummy_vec_env():
    """The shipped agents were trained through DummyVecEnv: their configs say so."""
    from agents.training.config import CONFIG_DIR, load_config

    for p in sorted(CONFIG_DIR.glob("*.yaml")):
        assert load_config(p, p.stem.split("_")[0], "tracking").vec_env == "dummy", p.name


def test_tensorboard_run_writes_an_events_file(tmp_path):
    pytest.importorskip("tensorboard")
    import yaml

    from agents.training.cli import main_train

    cfg = {
        "algo": "ppo",
        "timesteps": 256,
        "n_envs": 2,
        "vec_env": "native",
        "hyperparams": {
            "n_steps": 128,
            "batch_size": 64,
            "n_epochs": 1,
            "policy_kwargs": {"net_arch": [8]},
        },
        "eval": {"freq": 0, "episodes": 1, "scenarios": {"heldout": {}}},
        "checkpoint_freq": 0,
    }
    path = tmp_path / "c.yaml"
    path.write_text(yaml.safe_dump(cfg))
    tb = tmp_path / "tblogs"
    argv = ["--algo", "ppo", "--config", str(path), "--env-kwargs", '{"duration": 1.0}']
    argv += ["--out", str(tmp_path / "run"), "--no-progress", "--tensorboard", str(tb)]
    assert main_train(argv) == 0
    assert list(tb.rglob("events.out.tfevents.*"))
    from agents.training.cli import parse_train_args

    assert parse_train_args(["--algo", "ppo", "--tensorboard", "--no-progress"]).tensorboard is True
    assert parse_train_args(["--algo", "ppo"]).tensorboard is False
    with pytest.raises(ValueError, match="tensorboard"):
        TrainArgs(algo="ppo", tensorboard="")


def test_native_vec_env_refuses_an_id_of_another_vector_env():
    with pytest.raises(TypeError, match=r"NativeVecEnv needs an nh_envs id.*CartPole-v1"):
        NativeVecEnv("CartPole-v1", 2)
    with pytest.raises(TypeError, match=r"Pendulum-v1.*vector entry point None"):
        NativeVecEnv("Pendulum-v1", 2)
