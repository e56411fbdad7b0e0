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
    # -- Fierro & Lewis 1997 (docs/controllers.md, "Experiments from the papers") -----------
    # Values Fierro & Lewis (1997) leave out are chosen once (docs/controllers.md, after the experiments
    # table) and never tuned per controller.
    "nh_envs/FierroLewis1997Line-v0": {  # Fierro & Lewis (1997) §5.3: pvt vs backstepping vs NN
        "task": "tracking",
        "plant": "rigid",
        "robot": "fierro_lewis",  # Fierro & Lewis (1997) §5.1 robot; τ_max = 150 N m > the ≈ 92 N m peak
        "reference": "line",
        "start": (1.0, 2.0),  # Fierro & Lewis (1997) §5.3: "initial coordinates (1, 2)"
        "heading": -0.4636476090008061,  # atan(−1/2) = −26.565°: Fierro & Lewis (1997) §5.3's slope
        "speed": 0.5,  # v_r [m/s]: not in Fierro & Lewis (1997), chosen (docs/controllers.md)
        "initial_pose": (0.0, 0.0, 0.0),  # robot start: chosen (docs/controllers.md), exact
        "initial_velocity": (0.0, 0.0),  # ν(0) = 0 ≠ ν_c(0): what pvt never recovers from
        "friction": (0.02, 0.1),  # per wheel c_v [N m s], c_c [N m] (Ω_s = 0.1 rad/s): chosen
        "disturbance": {  # d_v = 1.0 sin 2t [N], d_ω = 0.5 cos 3t [N m]: chosen, bounded
            "kind": "sinusoid",
            "amplitude": (1.0, 0.5),
            "frequency": (2.0, 3.0),
            "phase": (0.0, 1.5707963267948966),  # cos 3t = sin(3t + π/2)
        },
        "max_error": 10.0,  # pvt drifts to ≈ 3.3 m: every controller must finish the run
        "dt": 0.02,  # control period [s] (docs/controllers.md: the comparison holds at 0.001-0.02)
        "duration": 20.0,  # Fierro & Lewis (1997) §5.3 figures; claim read over the last 25 % (15-20 s)
    },
    "nh_envs/FierroLewis1997Vertical-v0": {  # Fierro & Lewis (1997) §5.1: backstepping, forward/backward moves
        "task": "tracking",
        "plant": "rigid",
        "robot": "fierro_lewis",
        "reference": "vertical_line",  # x_r = 1, y_r = v_r t, θ_r = 90° (Fierro & Lewis (1997) §5.1)
        "x0": 1.0,
        "speed": 0.5,  # v_r [m/s]: not in Fierro & Lewis (1997), chosen as for the line
        "initial_pose": (2.0, 2.0, 0.0),  # Fierro & Lewis (1997) §5.1: [x0 y0 θ0] = [2 2 0]
        "initial_velocity": (0.0, 0.0),
        "dt": 0.02,
        "duration": 20.0,  # inside 1 cm by ≈ 6 s (tests/test_baselines_fierro.py asserts 8 s)
    },
    "nh_envs/FierroLewis1997Parking-v0": {  # Fierro & Lewis (1997) §5.2: NN point stabilization
        "task": "parking",
        "plant": "rigid",
        "robot": "fierro_lewis",
        "target": (0.0, 0.0, 0.0),  # Fierro & Lewis (1997) §4.2: the origin
        "initial_pose": (
            -1.0,
            1.0,
            0.0,
        ),  # chosen (docs/controllers.md): needs a reversing manoeuvre
        "initial_velocity": (0.0, 0.0),
        "dt": 0.02,
        "duration": 20.0,  # settles inside 5 cm / 5° by ≈ 10 s: twice that
    },
    # -- Dong & Xu 2001, Lang 2013, LAJD (2021) (docs/controllers.md experiments dong_xu_circle,
    # lang_ekf, slip_lemniscate; issue #4). An ε sweep: gym.make(id, epsilon=...) on the
    # flexible preset, gym.make(id, plant="flexible", epsilon=...) on the rigid ones.
    "nh_envs/DongXu2001-v0": {  # Dong & Xu (2001) §IV: adaptive chained-form tracking, unknown (m, I)
        "task": "tracking",
        "plant": "rigid",
        "robot": "dong_xu",  # Dong & Xu (2001) §IV: m = I = 1, R = 0.25, L = 0.5
        "reference": "circle",  # Dong & Xu (2001) §IV: q_d = (2 cos t, 2 sin t), counter-clockwise
        "radius": 2.0,
        "speed": 2.0,  # v_r = 2, ω_r = 1 (θ_r = t + π/2 in this convention)
        "initial_pose": (
            3.0,
            0.0,
            2.0707963267948966,
        ),  # Dong & Xu (2001) §IV: q(0) = (3, 0, 0.5 + π/2)
        "initial_velocity": (0.0, 0.0),  # Dong & Xu (2001) §IV: q̇(0) = 0
        "dt": 0.001,  # the paper's gains converge only for dt <= 0.005 (docs/controllers.md §4)
        "duration": 20.0,  # Dong & Xu (2001) Figs. 1-2 span 20 s
    },
    "nh_envs/Lang2013EKF-v0": {  # Lang (2013): EKF calibration of r, b + Kanayama wheel-speed law
        "task": "tracking",
        "plant": "rigid",
        "robot": "pioneer_p3at",  # Lang (2013)'s robot (nominal = the data-sheet geometry)
        # truth = nominal x factor: worn tyres (r 10 % smaller) and the wider effective track
        # of a skid-steer base (b 10 % larger); docs/controllers.md: nominal off by 10 %
        "mismatch": {"wheel_radius": 0.9, "half_track": 1.1},
        # the excitation is the reference (ekf_kanayama docstring): the circle whose nominal
        # feed-forward wheel speeds are Lang (2013)'s (4, 2) rad/s: v_r = 3 r = 0.33 m/s,
        # ω_r = r/b = 0.55 rad/s, radius v_r/ω_r = 3 b = 0.6 m
        "reference": "circle",
        "radius": 0.6,
        "speed": 0.33,
        "initial_pose": (0.6, 0.0, 1.5707963267948966),  # on the circle, tangent to it
        "initial_velocity": (0.0, 0.0),
        # chosen: a laser/mocap-grade pose (5 mm, 5 mrad) and encoder-rate noise; Lang (2013) gives none
        "noise": {"pose": 0.005, "wheel_speeds": 0.02},
        "dt": 0.02,
        "duration": 30.0,  # 2.6 laps; the estimates settle within 1 % in < 2 s
    },
    "nh_envs/SlipLemniscate2021-v0": {  # LAJD (2021) §4: slip-aware Serret-Frenet path following
        "task": "path_following",
        "plant": "flexible",
        "epsilon": 3e-5,  # LAJD (2021) §4.2 (slip is tiny there: sweep with epsilon=1e-3 ... 1e-2)
        "robot": "pioneer_p3dx",  # LAJD (2021) §4.1 parameters, look-ahead l = 0.2 m
        # the lemniscate of Bernoulli (figure_eight): it starts at its right tip, away from the
        # crossing, where the start projection of the Gerono "lemniscate" is ambiguous
        "reference": "figure_eight",
        "scale": 2.5,  # chosen (LAJD (2021) omits the size): 13.1 m lap, curvature <= 1.2 1/m
        "path_speed": (0.2, 1.0),  # rising v* [m/s] (LAJD (2021) §4.2's rising speed), chosen
        "dt": 0.02,
        "duration": 30.0,  # 18 m: 1.4 laps
    },
    # -- the pymunk plant (docs/models.md "Pymunk plant"; issue #7) --------------------------------
    "nh_envs/ParkingObstacles-v0": {  # parking in a walled, cluttered room; a collision fails
        "task": "parking",
        "plant": "pymunk",
        "robot": "pioneer_p3dx",  # collision box 0.48 m x 0.528 m (2b x 2.2b) around P0
        "target": (0.0, 0.0, 0.0),
        "arena": 3.0,  # walls at x, y = ±3 m
        # chosen: four pillars and four wall-side blocks just outside the 4 m start box (the
        # parking start is uniform in ±2 m around the target): any start pose and heading has
        # >= 0.24 m clearance (checked on 3000 seeds in tests/test_pymunk.py), so an episode
        # fails only if the manoeuvre swings wide
        "obstacles": [
            {"type": "circle", "center": [2.6, 2.6], "radius": 0.25},
            {"type": "circle", "center": [-2.6, 2.6], "radius": 0.25},
            {"type": "circle", "center": [-2.6, -2.6], "radius": 0.25},
            {"type": "circle", "center": [2.6, -2.6], "radius": 0.25},
            {"type": "box", "center": [0.0, 2.75], "size": [1.2, 0.3], "angle": 0.0},
            {"type": "box", "center": [0.0, -2.75], "size": [1.2, 0.3], "angle": 0.0},
            {"type": "box", "center": [2.75, 0.0], "size": [0.3, 1.2], "angle": 0.0},
            {"type": "box", "center": [-2.75, 0.0], "size": [0.3, 1.2], "angle": 0.0},
        ],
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
