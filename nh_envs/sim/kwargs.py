"""The env's keyword arguments, listed once: name, accepted type, default and meaning.

:data:`ENV_KWARG_SPECS` is the one list. :class:`~nh_envs.env.NonholonomicEnv` takes its
kwargs from it (anything else goes to the reference's factory, flat: ``radius=``, ``speed=``
...), its docstring's *Arguments* section is generated from it (:func:`arguments_doc`), and
:data:`ENV_KWARGS` is the tuple of names derived from it. :mod:`nh_envs.sim.config` validates
the values.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

__all__ = ["EnvKwarg", "ENV_KWARG_SPECS", "ENV_KWARGS", "split_kwargs", "arguments_doc"]


@dataclass(frozen=True, slots=True)
class EnvKwarg:
    """One keyword argument of the env."""

    name: str
    type: str  # what it accepts, as the docs write it
    default: Any  # its default (a JSON-able value or None)
    doc: str  # what it means, with units


ENV_KWARG_SPECS: tuple[EnvKwarg, ...] = (
    EnvKwarg(
        "plant",
        "str",
        "rigid",
        '"rigid" (no slip), "flexible" (ε-slip, with epsilon=, grip=) or "pymunk" '
        "(with grip=, obstacles=, arena=)",
    ),
    EnvKwarg(
        "robot",
        "str | RobotParams",
        "pioneer_p3dx",
        "the nominal robot: a preset name (nh_envs.PRESETS) or a RobotParams",
    ),
    EnvKwarg(
        "reference",
        "str | Reference | Path | TargetPose | None",
        None,
        "the reference (tracking) or path (path following) by name or object "
        "(None: lemniscate); its own kwargs are passed flat",
    ),
    EnvKwarg("target", "(x, y, θ) | None", None, "the parking target pose [m, m, rad]"),
    EnvKwarg(
        "path_speed",
        "float | (v_start, v_end) | None",
        None,
        "the path-following speed profile [m/s] (None: 0.5)",
    ),
    EnvKwarg("dt", "float", 0.02, "the control period, in (0, 1] [s]"),
    EnvKwarg("duration", "float", 20.0, "the episode length, in [dt, 1e4] [s] (truncation there)"),
    EnvKwarg(
        "n_substeps", "int | None", None, "plant substeps per control period (None: the plant's)"
    ),
    EnvKwarg(
        "friction",
        "(c_v, c_c) | {viscous, coulomb} | None",
        None,
        "the true per-wheel shaft friction [N m s], [N m] (the nominal model does not know it)",
    ),
    EnvKwarg(
        "mismatch",
        "dict[str, float] | None",
        None,
        'factors on the true robot\'s fields, e.g. {"mass": 1.5}; "torque_limit" scales the '
        "true actuators' limit",
    ),
    EnvKwarg(
        "disturbance",
        "None | str | dict",
        None,
        'the disturbance torques τ_d: None, "noise" or {"kind": "sinusoid", "amplitude": ...}',
    ),
    EnvKwarg(
        "noise",
        "float | {pose, wheel_speeds} | None",
        None,
        "σ of the Gaussian measurement noise on the pose [m, m, rad] and wheel speeds [rad/s]",
    ),
    EnvKwarg(
        "observation",
        "str",
        "task",
        '"task" (robot-frame errors, for RL) or "measurement" (the full measurement vector)',
    ),
    EnvKwarg(
        "action_delay", "bool", False, "apply the previous action (a one-step actuation delay)"
    ),
    EnvKwarg(
        "init_position", "float", 0.1, "half-width of the uniform start offset in x and y [m]"
    ),
    EnvKwarg("init_heading", "float", 0.1, "half-width of the uniform start offset in θ [rad]"),
    EnvKwarg(
        "initial_pose", "(x, y, θ) | None", None, "a fixed start pose (None: the drawn offset)"
    ),
    EnvKwarg("initial_velocity", "(v, ω)", (0.0, 0.0), "the start velocity [m/s, rad/s]"),
    EnvKwarg(
        "max_error", "float | None", None, "the lost-the-reference distance [m] (None: the task's)"
    ),
    EnvKwarg("epsilon", "float | None", None, "the flexible plant's slip parameter ε"),
    EnvKwarg("grip", "float | None", None, "the friction coefficient µ_f of a gripping wheel"),
    EnvKwarg("obstacles", "list[dict] | None", None, "the pymunk plant's obstacles"),
    EnvKwarg("arena", "float | (w, h) | None", None, "the pymunk plant's walled arena [m]"),
    EnvKwarg(
        "collision_terminates",
        "bool | None",
        None,
        "whether a collision ends the episode (None: for parking only)",
    ),
    EnvKwarg(
        "randomize",
        "dict | None",
        None,
        "per-episode domain randomisation ranges (nh_envs.sim.randomization)",
    ),
    EnvKwarg("render_mode", "str | None", None, '"rgb_array", "human" or None'),
)

#: the keyword arguments of NonholonomicEnv (anything else goes to the reference)
ENV_KWARGS: tuple[str, ...] = tuple(k.name for k in ENV_KWARG_SPECS)


def split_kwargs(kwargs: Mapping[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    """``(every env kwarg, with its default where not given; the reference's kwargs)``."""
    env = {k.name: kwargs.get(k.name, k.default) for k in ENV_KWARG_SPECS}
    return env, {k: v for k, v in kwargs.items() if k not in env}


def arguments_doc(indent: str = "    ") -> str:
    """The env docstring's *Arguments* section, one entry per kwarg."""
    lines = [f"{indent}* ``task``: ``str``, default ``'tracking'`` (set by the id)."]
    for k in ENV_KWARG_SPECS:
        lines.append(f"{indent}* ``{k.name}``: ``{k.type}``, default ``{k.default!r}``: {k.doc}.")
    return "\n".join(lines)
