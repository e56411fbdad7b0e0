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
    # -- Fierro & Lewis 1997 (seed 001; controllers.md experiments fierro_*; issue #4) ----------
    # Values 001 leaves out are chosen once (controllers.md, paragraph after the experiments
    # table) and never tuned per controller.
    "nh_envs/FierroLewis1997Line-v0": {  # 001 §5.3: pvt vs backstepping vs NN
        "task": "tracking",
        "plant": "rigid",
        "robot": "fierro_lewis",  # 001 §5.1 robot; τ_max = 150 N m > the ≈ 92 N m peak
        "reference": "line",
        "start": (1.0, 2.0),  # 001 §5.3: "initial coordinates (1, 2)"
        "heading": -0.4636476090008061,  # atan(−1/2) = −26.565°: 001 §5.3's slope
        "speed": 0.5,  # v_r [m/s]: not in 001, chosen (controllers.md)
        "initial_pose": (0.0, 0.0, 0.0),  # robot start: chosen (controllers.md), exact
        "initial_velocity": (0.0, 0.0),  # ν(0) = 0 ≠ ν_c(0): what pvt never recovers from
        "friction": (0.02, 0.1),  # per wheel c_v [N m s], c_c [N m] (Ω_s = 0.1 rad/s): chosen
        "disturbance": {  # d_v = 1.0 sin 2t [N], d_ω = 0.5 cos 3t [N m]: chosen, bounded
            "kind": "sinusoid",
            "amplitude": (1.0, 0.5),
            "frequency": (2.0, 3.0),
            "phase": (0.0, 1.5707963267948966),  # cos 3t = sin(3t + π/2)
        },
        "max_error": 10.0,  # pvt drifts to ≈ 3.3 m: every controller must finish the run
        "dt": 0.02,  # control period [s] (controllers.md: the comparison holds at 0.001-0.02)
        "duration": 20.0,  # 001 §5.3 figures; claim read over the last 25 % (15-20 s)
    },
    "nh_envs/FierroLewis1997Vertical-v0": {  # 001 §5.1: backstepping, forward/backward moves
        "task": "tracking",
        "plant": "rigid",
        "robot": "fierro_lewis",
        "reference": "vertical_line",  # x_r = 1, y_r = v_r t, θ_r = 90° (001 §5.1)
        "x0": 1.0,
        "speed": 0.5,  # v_r [m/s]: not in 001, chosen as for the line
        "initial_pose": (2.0, 2.0, 0.0),  # 001 §5.1: [x0 y0 θ0] = [2 2 0]
        "initial_velocity": (0.0, 0.0),
        "dt": 0.02,
        "duration": 20.0,  # converges to < 1 cm by ≈ 6 s (tests/test_baselines_fierro.py)
    },
    "nh_envs/FierroLewis1997Parking-v0": {  # 001 §5.2: NN point stabilization
        "task": "parking",
        "plant": "rigid",
        "robot": "fierro_lewis",
        "target": (0.0, 0.0, 0.0),  # 001 §4.2: the origin
        "initial_pose": (-1.0, 1.0, 0.0),  # chosen (controllers.md): needs a reversing manoeuvre
        "initial_velocity": (0.0, 0.0),
        "dt": 0.02,
        "duration": 20.0,  # settles inside 5 cm / 5° by ≈ 10 s: twice that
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
