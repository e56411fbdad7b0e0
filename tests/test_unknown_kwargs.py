"""An unknown kwarg raises a ``TypeError`` that is clear and follows Python's convention.

The message names the valid kwargs (for a reference, the keys it takes) and carries Python's
own phrase, ``got an unexpected keyword argument 'NAME'``, for the first unknown name, as
``def f(**named)`` raises it: tools match on that phrase (TorchRL's ``GymEnv`` drops
``frameskip=`` when it sees it; tests/test_torchrl.py). Covered: the env (every registered id),
its vector env, the references (flat kwargs) and the plants.
"""

from __future__ import annotations

import dataclasses
import re
from typing import Any

import gymnasium as gym
import pytest

import nh_envs  # noqa: F401  (registers the ids)
from nh_envs.dynamics.plant import PLANTS, make_plant
from nh_envs.errors import unexpected_kwargs
from nh_envs.references import make_reference
from nh_envs.references.paths import make_path
from nh_envs.references.registry import REFERENCES
from nh_envs.registration import ENV_IDS

ALL_IDS = sorted(ENV_IDS)


def _phrase(name: str) -> str:
    return re.escape(f"got an unexpected keyword argument '{name}'")


def _reference_keys(name: str) -> list[str]:
    cls: Any = REFERENCES[name]  # a dataclass
    return sorted(f.name for f in dataclasses.fields(cls) if f.init)


def _check_env_message(env_id: str, message: str) -> None:
    """Today's clear part: the env kwargs, and for a reference the keys it takes."""
    spec = ENV_IDS[env_id]
    assert "frameskip" in message and "zz_second" in message  # every unknown name
    assert "env kwargs" in message and "'duration'" in message, message
    if spec["task"] != "parking":
        keys = _reference_keys(spec["reference"])
        assert f"valid: {keys}" in message, message


@pytest.mark.parametrize("env_id", ALL_IDS)
def test_env_unknown_kwarg(env_id):
    with pytest.raises(TypeError, match=_phrase("frameskip")) as err:
        gym.make(env_id, frameskip=4, zz_second=1)
    _check_env_message(env_id, str(err.value))


@pytest.mark.parametrize("env_id", ALL_IDS)
def test_vector_env_unknown_kwarg(env_id):
    with pytest.raises(TypeError, match=_phrase("frameskip")) as err:
        gym.make_vec(
            env_id, num_envs=2, vectorization_mode="vector_entry_point", frameskip=4, zz_second=1
        )
    _check_env_message(env_id, str(err.value))
    assert "vector env's own kwargs ['num_envs', 'autoreset_mode', 'measurement_info']" in str(
        err.value
    )


def test_the_first_unknown_name_in_call_order_is_named():
    """Python names the first unknown keyword as passed, not in sorted order."""
    with pytest.raises(TypeError, match=_phrase("zz_first")):
        gym.make("nh_envs/Tracking-v0", zz_first=1, aa_second=2)
    with pytest.raises(TypeError, match=_phrase("zz_first")):
        gym.make("nh_envs/Parking-v0", zz_first=1, aa_second=2)


@pytest.mark.parametrize("name", sorted(REFERENCES))
def test_reference_unknown_kwarg(name):
    with pytest.raises(TypeError, match=_phrase("frameskip")) as err:
        make_reference(name, frameskip=4, zz_second=1)
    msg = str(err.value)
    assert f"reference {name!r}" in msg and f"valid: {_reference_keys(name)}" in msg
    assert "['frameskip', 'zz_second']" in msg
    with pytest.raises(TypeError, match=_phrase("frameskip")):
        make_path(name, frameskip=4)


@pytest.mark.parametrize("name", sorted(PLANTS))
def test_plant_unknown_kwarg(name):
    if name == "pymunk":
        pytest.importorskip("pymunk")
    with pytest.raises(TypeError, match=_phrase("frameskip")) as err:
        make_plant(name, frameskip=4)
    assert f"plant {name!r}" in str(err.value) and "'n_substeps'" in str(err.value)


@pytest.mark.parametrize(
    "env_id, option",
    [
        ("nh_envs/Tracking-v0", "epsilon"),  # the rigid plant has no ε
        ("nh_envs/SlipLemniscate2021-v0", "arena"),  # the flexible plant has no walls
        ("nh_envs/ParkingObstacles-v0", "epsilon"),  # the pymunk plant has no ε
    ],
)
def test_plant_option_the_plant_does_not_take(env_id, option):
    """An env kwarg that sets a plant option the id's plant does not have."""
    with pytest.raises(TypeError, match=_phrase(option)) as err:
        gym.make(env_id, **{option: 3.0})
    assert "it accepts" in str(err.value)


def test_unexpected_kwargs_helper():
    err = unexpected_kwargs("thing", ["b", "a"], "valid: ['c']")
    assert isinstance(err, TypeError)
    assert str(err) == (
        "thing got an unexpected keyword argument 'b'; unknown key(s) ['a', 'b']; valid: ['c']"
    )
    with pytest.raises(ValueError):
        unexpected_kwargs("thing", [], "")
