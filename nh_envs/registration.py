"""Every Gymnasium id of nh-envs, registered in this one place with flat, JSON-able kwargs.

The time limit of each id is its ``duration`` kwarg (the env truncates at ``duration / dt``
steps, so ``gym.make(id, duration=40)`` changes it consistently); it lives here, in the spec's
kwargs. A change in dynamics bumps the ``-vN`` suffix (``NonholonomicEnv``'s Version History).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym

__all__ = ["ENV_IDS", "register_all"]

_ENTRY = "nh_envs.env:NonholonomicEnv"
_VECTOR_ENTRY = "nh_envs.vector:NonholonomicVectorEnv"

#: id -> default kwargs of NonholonomicEnv
ENV_IDS: dict[str, dict[str, Any]] = {
    # -- generic tasks (issue: core) ------------------------------------------------------
    "nh_envs/Tracking-v0": {
        "task": "tracking",
        "plant": "rigid",
        "robot": "pioneer_p3dx",
        "reference": "lemniscate",
        "dt": 0.02,
        "duration": 30.0,
    },
    "nh_envs/PathFollowing-v0": {
        "task": "path_following",
        "plant": "rigid",
        "robot": "pioneer_p3dx",
        "reference": "lemniscate",
        "path_speed": 0.5,
        "dt": 0.02,
        "duration": 30.0,
    },
    "nh_envs/Parking-v0": {
        "task": "parking",
        "plant": "rigid",
        "robot": "pioneer_p3dx",
        "dt": 0.02,
        "duration": 20.0,
    },
}


def register_all() -> None:
    """Register every id of :data:`ENV_IDS` (idempotent)."""
    for env_id, kwargs in ENV_IDS.items():
        if env_id in gym.registry:
            continue
        gym.register(
            id=env_id,
            entry_point=_ENTRY,
            vector_entry_point=_VECTOR_ENTRY,
            kwargs=dict(kwargs),
        )
