"""The envs through TorchRL, as a TorchRL user builds them (skipped without TorchRL).

``torchrl.envs.GymEnv(id)`` builds every registered id (it passes ``frameskip=`` first and drops
it on Python's ``unexpected keyword argument 'frameskip'``) and passes ``check_env_specs``;
``GymWrapper`` over the native vector env passes it in the two autoreset modes TorchRL takes,
``SAME_STEP`` and ``DISABLED`` (docs/compatibility.md).
"""

from __future__ import annotations

import gymnasium as gym
import pytest

pytest.importorskip("torchrl")
torch = pytest.importorskip("torch")

from torchrl.envs import GymEnv, GymWrapper  # noqa: E402
from torchrl.envs.utils import check_env_specs  # noqa: E402

import nh_envs  # noqa: E402, F401  (registers the ids)
from nh_envs.registration import ENV_IDS  # noqa: E402

torch.set_num_threads(1)
ALL_IDS = sorted(ENV_IDS)


@pytest.mark.parametrize("env_id", ALL_IDS)
def test_gym_env_builds_and_passes_check_env_specs(env_id):
    env = GymEnv(env_id, duration=8 * ENV_IDS[env_id]["dt"])  # 8-step episodes
    assert env.wrapper_frame_skip == 1  # frameskip was dropped, not applied by the env
    check_env_specs(env, seed=0)
    td = env.rollout(12, break_when_any_done=False)  # crosses the end of an episode
    assert td["next", "done"].any()
    env.close()


def test_gym_env_without_kwargs_passes_check_env_specs():
    """The registered id as it is (only its own kwargs)."""
    env = GymEnv("nh_envs/Tracking-v0")
    check_env_specs(env, seed=0)
    env.close()


# TorchRL 0.14's info reader of a SAME_STEP env (terminal_obs_reader) infers one spec per
# top-level info key and takes a nested dict for one tensor: the nested "measurement" info fails
# check_env_specs, so a TorchRL user passes measurement_info=False (docs/compatibility.md).
# DISABLED reads no infos.
@pytest.mark.parametrize(
    "mode, vkw",
    [("same_step", {"measurement_info": False}), ("disabled", {})],
    ids=["same_step", "disabled"],
)
@pytest.mark.parametrize(
    "env_id, kw",
    [
        ("nh_envs/Tracking-v0", {"duration": 0.1, "max_error": 0.15}),
        ("nh_envs/ParkingObstacles-v0", {"duration": 0.1}),
        (
            "nh_envs/Tracking-v0",
            {"duration": 0.1, "randomize": {"payload": [0.9, 1.5], "plant": ["rigid", "flexible"]}},
        ),
    ],
)
def test_gym_wrapper_over_the_native_vector_env(env_id, kw, mode, vkw):
    venv = gym.make_vec(
        env_id,
        num_envs=4,
        vectorization_mode="vector_entry_point",
        autoreset_mode=mode,
        **vkw,
        **kw,
    )
    env = GymWrapper(venv)
    assert env.batch_size == torch.Size([4])
    check_env_specs(env, seed=0)
    td = env.rollout(15, break_when_any_done=False)  # 5-step episodes: several resets
    assert td["next", "done"].any()
    env.close()


def test_gym_wrapper_refuses_next_step():
    """TorchRL refuses NEXT_STEP (the default): the mode must be chosen."""
    venv = gym.make_vec("nh_envs/Tracking-v0", num_envs=2, vectorization_mode="vector_entry_point")
    with pytest.raises(RuntimeError, match="SAME_STEP or DISABLED"):
        GymWrapper(venv)
