"""The pymunk plant's scene: its walled arena, static obstacles and the robot's footprint.

The JSON-able options ``obstacles=``, ``arena=`` and ``footprint=`` of ``plant="pymunk"``
(docs/models.md, "Pymunk plant"), validated here without importing pymunk, so a bad option is
refused with a message that names it before any engine is built.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..validation import choice, known_keys, pair, positive, real

__all__ = ["DEFAULT_ARENA", "Obstacle", "parse_obstacles", "parse_arena", "footprint_size"]

#: default arena half-extent [m]: walls far beyond every tracking reference of the suite
DEFAULT_ARENA = 100.0


@dataclass(frozen=True, slots=True)
class Obstacle:
    """A static obstacle: a circle (``center``, ``radius``) or a box (``center``, ``size`` =
    (width, height) along its own axes, rotated by ``angle``) [m, rad]."""

    kind: str  # "circle" or "box"
    center: tuple[float, float]  # [m]
    radius: float = 0.0  # circle radius [m]
    size: tuple[float, float] = (0.0, 0.0)  # box (width, height) [m]
    angle: float = 0.0  # box rotation, counter-clockwise [rad]


_OBSTACLE_KEYS = {
    "circle": {"type", "center", "radius"},
    "box": {"type", "center", "size", "angle"},
}


def parse_obstacles(obstacles: Any) -> tuple[Obstacle, ...]:
    """Validate ``obstacles=``: a list of ``{"type": "circle", "center": [x, y], "radius": r}``
    and ``{"type": "box", "center": [x, y], "size": [w, h], "angle": a}`` (``angle`` optional,
    rad). Unknown keys raise ``TypeError``, bad values ``ValueError`` naming the obstacle."""
    if obstacles is None:
        return ()
    if (
        isinstance(obstacles, Mapping)
        or not isinstance(obstacles, Sequence)
        or isinstance(obstacles, (str, bytes))
    ):
        raise ValueError(f"obstacles must be a list of dicts, got {obstacles!r}")
    out = []
    for i, ob in enumerate(obstacles):
        if isinstance(ob, Obstacle):
            out.append(ob)
            continue
        name = f"obstacles[{i}]"
        if not isinstance(ob, Mapping):
            raise ValueError(f"{name} must be a dict, got {ob!r}")
        kind = choice(f"{name}['type']", ob.get("type"), _OBSTACLE_KEYS)
        known_keys(f"{name} ({kind})", ob, sorted(_OBSTACLE_KEYS[kind]))
        if "center" not in ob:
            raise ValueError(f"{name} needs a 'center' [x, y]")
        center = pair(f"{name}['center']", ob["center"])
        if kind == "circle":
            if "radius" not in ob:
                raise ValueError(f"{name} (circle) needs a 'radius' [m]")
            r = positive(f"{name}['radius']", ob["radius"], unit="m")
            out.append(Obstacle("circle", center, radius=r))
        else:
            if "size" not in ob:
                raise ValueError(f"{name} (box) needs a 'size' [width, height]")
            size = pair(f"{name}['size']", ob["size"], lo=0.0, lo_open=True)
            angle = real(f"{name}['angle']", ob.get("angle", 0.0), unit="rad")
            out.append(Obstacle("box", center, size=size, angle=angle))
    return tuple(out)


def parse_arena(arena: Any) -> tuple[float, float]:
    """Validate ``arena=``: a half-extent ``A`` (walls at ``x, y = ±A``) or a pair
    ``[A_x, A_y]``, each > 0 [m]; ``math.inf`` means no walls."""
    if isinstance(arena, (Sequence, np.ndarray)) and not isinstance(arena, (str, bytes)):
        if len(arena) != 2:
            raise ValueError(f"arena must be one half-extent or [A_x, A_y] [m], got {arena!r}")
        vals = [arena[0], arena[1]]
    else:
        vals = [arena, arena]
    ax, ay = (real("arena", v, lo=0.0, lo_open=True, finite=False, unit="m") for v in vals)
    return ax, ay


def footprint_size(footprint: Any, half_track: float) -> tuple[float, float]:
    """``(length, width)`` of the collision box [m]: ``footprint`` or ``(2b, 2.2b)``."""
    if footprint is None:
        return 2.0 * half_track, 2.2 * half_track
    return pair("footprint", footprint, lo=0.0, lo_open=True)
