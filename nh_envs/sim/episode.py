"""What one reset draws: the task, the true robot, the disturbance and the start state.

The single and the vector env call :func:`new_episode` with their seeded generators (the vector
env one generator per sub-env), so a sub-env seeded ``s + i`` draws what a single env seeded
``s + i`` draws.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..dynamics.bounds import check_start
from ..dynamics.disturbance import Disturbance
from ..params import RobotParams
from ..validation import pair, triple
from .config import EnvConfig
from .randomization import EpisodeDraw
from .tasks import ParkingTask, Task

__all__ = ["Episode", "new_episode", "RESET_OPTIONS"]

#: the keys ``reset(options=...)`` accepts
RESET_OPTIONS = ("pose", "velocity")


@dataclass
class Episode:
    """What one reset draws: the task, the robots, the disturbance and the start state."""

    task: Task
    nominal: RobotParams
    robot: RobotParams  # the plant's true robot
    disturbance: Disturbance | None
    pose: tuple[float, float, float]
    velocity: tuple[float, float]


def _start_offset(
    task: Task, rng: np.random.Generator, init_position: float, init_heading: float
) -> tuple[float, float, float]:
    """The seeded start pose: the reference's start plus a uniform offset; parking starts
    uniformly in a 2 m box around the target (at least 0.5 m away) with any heading."""
    if isinstance(task, ParkingTask):
        tx, ty, _ = task.start_pose()
        while True:
            ox, oy = rng.uniform(-2.0, 2.0, size=2)
            if ox * ox + oy * oy >= 0.25:
                break
        return tx + float(ox), ty + float(oy), float(rng.uniform(-math.pi, math.pi))
    x0, y0, th0 = task.start_pose()
    off = rng.uniform(-1.0, 1.0, size=3)
    return (
        x0 + init_position * float(off[0]),
        y0 + init_position * float(off[1]),
        th0 + init_heading * float(off[2]),
    )


def new_episode(
    cfg: EnvConfig,
    task: Task,
    rng: np.random.Generator,
    options: Mapping[str, Any] | None,
    draw: EpisodeDraw | None = None,
) -> Episode:
    """Draw one episode from the env's seeded generator.

    ``options`` may hold ``pose`` (x, y, θ) and ``velocity`` (v, ω): they set the start exactly.
    The start must be valid (:func:`~nh_envs.dynamics.bounds.check_start`: ``|x|, |y| ≤ 1e6 m``,
    ``|θ| ≤ 1e6 rad``, ``(v, ω)`` within the true robot's bounds), else ``ValueError`` naming
    the option.
    Without them the start is ``cfg.initial_pose`` if given, else the seeded start offset.
    ``draw`` (from ``randomize=``, :class:`~nh_envs.sim.randomization.EpisodeDraw`) changes the
    true robot, the disturbance and the start-offset widths; the nominal robot stays
    ``cfg.robot``. Every number is drawn in a fixed order, whether or not the options override
    it (determinism).
    """
    if options is not None and not isinstance(options, Mapping):
        raise TypeError(f"reset options must be a dict or None, got {options!r}")
    options = dict(options or {})
    unknown = sorted(set(options) - set(RESET_OPTIONS))
    if unknown:
        raise ValueError(
            f"reset options got unknown key(s) {unknown}; valid: {', '.join(RESET_OPTIONS)}"
        )
    nominal = cfg.robot
    robot = cfg.true_robot(nominal)
    init_position, init_heading, dist_spec = cfg.init_position, cfg.init_heading, cfg.disturbance
    if draw is not None:
        robot = draw.true_robot(robot)
        if draw.init_position is not None:
            init_position = draw.init_position
        if draw.init_heading is not None:
            init_heading = draw.init_heading
        if draw.disturbance is not None:
            dist_spec = draw.disturbance
    drawn = _start_offset(task, rng, init_position, init_heading)
    dist = dist_spec.draw(rng) if dist_spec.kind != "none" else None
    if "pose" in options:
        pose_name = "options['pose']"
        pose = triple(pose_name, options["pose"], what="(x, y, θ)")
    elif cfg.initial_pose is not None:
        pose_name, pose = "initial_pose", cfg.initial_pose
    else:
        pose_name = "the start pose (the task's start plus the init_position/init_heading offset)"
        pose = drawn
    if "velocity" in options:
        velocity_name = "options['velocity']"
        velocity = pair(velocity_name, options["velocity"], what="(v, ω)")
    else:
        velocity_name, velocity = "initial_velocity", cfg.initial_velocity
    # a start state must be valid (finite, within the physical bounds of dynamics.bounds)
    check_start(pose, velocity, robot, pose_name=pose_name, velocity_name=velocity_name)
    return Episode(task, nominal, robot, dist, pose, velocity)
