"""Rendering of :class:`~nh_envs.env.NonholonomicEnv`: ``rgb_array`` (headless) and ``human``.

``env.render()`` builds one :class:`Renderer` lazily. A frame (top-down, world axes, 1 m grid)
shows the reference (a trajectory or path as a line, a parking target as a pose arrow) with
its current point, the robot's trail (``env.trail``), the robot (body, the two wheels,
heading), and on the flexible plant an arrow of the lateral slip velocity (from the plant's
``observe``; the text gives its value). The view fits the reference and the start pose and
grows if the robot leaves it.

pygame is imported here only; without it an ImportError names ``pip install 'nh-envs[render]'``.
``rgb_array`` needs no display (it draws on an off-screen surface; ``SDL_VIDEODRIVER=dummy``
also works for ``human`` on a headless machine).
"""

from __future__ import annotations

import math
import os
from typing import Any

import numpy as np

__all__ = ["Renderer", "SIZE"]

SIZE = (600, 600)  # frame width, height [px]
_MARGIN = 0.6  # [m] around the reference
_BG = (250, 250, 248)
_GRID = (225, 225, 225)
_REF = (120, 120, 120)
_REF_POINT = (220, 40, 40)
_TRAIL = (40, 110, 220)
_BODY = (60, 150, 90)
_WHEEL = (30, 30, 30)
_HEAD = (250, 250, 250)
_SLIP = (230, 120, 0)
_TEXT = (20, 20, 20)
_SLIP_SCALE = 600.0  # arrow length [px] per m/s of lateral slip (capped)


def _pygame() -> Any:
    os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
    try:
        import pygame
    except ImportError as exc:
        raise ImportError(
            f"rendering needs pygame ({exc.name} is missing); install it with: "
            "pip install 'nh-envs[render]'"
        ) from exc
    return pygame


class Renderer:
    """Draws frames of one env; ``render(mode)`` returns an ``(H, W, 3)`` uint8 array for
    ``"rgb_array"`` and ``None`` for ``"human"`` (a window at ``metadata["render_fps"]``)."""

    def __init__(self, env: Any) -> None:
        self.pg = _pygame()
        self.env = env
        self.size = SIZE
        self.surface = self.pg.Surface(self.size)
        self.pg.font.init()
        self.font = self.pg.font.Font(None, 20)
        self.window: Any = None
        self.clock: Any = None
        self._episode: Any = None
        self._ref_pts: np.ndarray = np.zeros((0, 2))
        self._bounds = (-1.0, 1.0, -1.0, 1.0)

    # -- geometry --------------------------------------------------------------------------
    def _reference_points(self) -> np.ndarray:
        task = self.env.task
        if hasattr(task, "target"):  # parking
            t = task.target
            return np.array([[float(t.x), float(t.y)]])
        if hasattr(task, "path"):  # path following
            path = task.path
            s = np.linspace(0.0, float(path.length), 400)
            pts = [path.sample_s(float(si), math) for si in s]
            return np.array([[p.x, p.y] for p in pts], dtype=float)
        ref = task.reference
        ts = np.linspace(0.0, float(self.env.config.duration), 400)
        return np.array([ref.position(float(t), math) for t in ts], dtype=float)

    def _fit(self, pts: np.ndarray) -> None:
        lo, hi = pts.min(axis=0) - _MARGIN, pts.max(axis=0) + _MARGIN
        # at least 5 m (a parking target) or 16 half-tracks wide, so the robot stays small
        width = 5.0 if len(self._ref_pts) == 1 else 16.0 * float(self.env.true_robot.half_track)
        c, half = (lo + hi) / 2.0, max(float(max(hi - lo)), width) / 2.0
        self._bounds = (c[0] - half, c[0] + half, c[1] - half, c[1] + half)

    def _new_episode(self) -> None:
        self._episode = getattr(self.env, "_episode", None)
        self._ref_pts = self._reference_points()
        s = self.env.state
        self._fit(np.vstack([self._ref_pts, [[s[0], s[1]]]]))

    def _pxs(self, pts: Any) -> list[tuple[int, int]]:
        """Pixel coordinates of world points ``(n, 2)`` (vectorised)."""
        a = np.asarray(pts, dtype=float).reshape(-1, 2)
        x0, x1, y0, y1 = self._bounds
        w, h = self.size
        px = np.rint((a[:, 0] - x0) / (x1 - x0) * w).astype(int)
        py = np.rint((y1 - a[:, 1]) / (y1 - y0) * h).astype(int)
        return list(zip(px.tolist(), py.tolist()))

    def _px(self, x: float, y: float) -> tuple[int, int]:
        x0, x1, y0, y1 = self._bounds
        w, h = self.size
        return int(round((x - x0) / (x1 - x0) * w)), int(round((y1 - y) / (y1 - y0) * h))

    @property
    def scale(self) -> float:
        """Pixels per metre."""
        return self.size[0] / (self._bounds[1] - self._bounds[0])

    # -- drawing ---------------------------------------------------------------------------
    def _grid(self) -> None:
        pg, surf = self.pg, self.surface
        x0, x1, y0, y1 = self._bounds
        step = 1.0 if (x1 - x0) < 20 else 5.0
        for gx in np.arange(math.ceil(x0 / step) * step, x1, step):
            pg.draw.line(surf, _GRID, self._px(gx, y0), self._px(gx, y1), 1)
        for gy in np.arange(math.ceil(y0 / step) * step, y1, step):
            pg.draw.line(surf, _GRID, self._px(x0, gy), self._px(x1, gy), 1)

    def _pose_arrow(
        self, x: float, y: float, th: float, color: tuple[int, int, int], length: float
    ) -> None:
        tip = (x + length * math.cos(th), y + length * math.sin(th))
        self.pg.draw.line(self.surface, color, self._px(x, y), self._px(*tip), 3)
        self.pg.draw.circle(self.surface, color, self._px(x, y), 5, 2)

    def _robot(self, x: float, y: float, th: float) -> None:
        pg, surf = self.pg, self.surface
        robot = self.env.true_robot
        b = max(float(robot.half_track), 8.0 / self.scale)  # at least 8 px
        r = max(float(robot.wheel_radius), 0.5 * b)
        c, s = math.cos(th), math.sin(th)

        def world(px: float, py: float) -> tuple[int, int]:  # body frame -> pixels
            return self._px(x + c * px - s * py, y + s * px + c * py)

        body = [
            world(1.2 * b, 0.8 * b),
            world(-0.9 * b, 0.8 * b),
            world(-0.9 * b, -0.8 * b),
            world(1.2 * b, -0.8 * b),
        ]
        pg.draw.polygon(surf, _BODY, body)
        for side in (1.0, -1.0):  # wheels on the axle at ±b
            wy = side * b
            wheel = [
                world(r, wy + 0.15 * b),
                world(-r, wy + 0.15 * b),
                world(-r, wy - 0.15 * b),
                world(r, wy - 0.15 * b),
            ]
            pg.draw.polygon(surf, _WHEEL, wheel)
        pg.draw.line(surf, _HEAD, world(0.0, 0.0), world(1.1 * b, 0.0), 3)
        pg.draw.circle(surf, _WHEEL, world(0.0, 0.0), 3)

    def _slip(self, x: float, y: float, th: float) -> float | None:
        env = self.env
        if getattr(env.plant, "name", "") != "flexible":
            return None
        slip_w = float(env.plant.observe_scalar(env.state, env.true_robot)[4])
        n = (-math.sin(th), math.cos(th))  # lateral direction of the body
        length = max(-150.0, min(150.0, _SLIP_SCALE * slip_w)) / self.scale  # [m]
        if abs(length) * self.scale >= 2.0:
            tip = (x + n[0] * length, y + n[1] * length)
            p0, p1 = self._px(x, y), self._px(*tip)
            self.pg.draw.line(self.surface, _SLIP, p0, p1, 3)
            ang = math.atan2(p1[1] - p0[1], p1[0] - p0[0])
            for da in (2.6, -2.6):
                q = (p1[0] + 9 * math.cos(ang + da), p1[1] + 9 * math.sin(ang + da))
                self.pg.draw.line(self.surface, _SLIP, p1, (int(q[0]), int(q[1])), 3)
        return slip_w

    def _text(self, lines: list[str]) -> None:
        for i, line in enumerate(lines):
            img = self.font.render(line, True, _TEXT)
            self.surface.blit(img, (8, 6 + 18 * i))

    def draw(self) -> None:
        """Draw the current state of the env on the off-screen surface."""
        env = self.env
        if self._episode is not getattr(env, "_episode", None) or not len(self._ref_pts):
            self._new_episode()
        s = env.state
        x, y, th = float(s[0]), float(s[1]), float(s[2])
        x0, x1, y0, y1 = self._bounds
        pad = 0.3
        if not (x0 + pad < x < x1 - pad and y0 + pad < y < y1 - pad):  # keep the robot in view
            self._fit(
                np.vstack(
                    [self._ref_pts, np.asarray(env.trail, dtype=float).reshape(-1, 2), [[x, y]]]
                )
            )
        pg, surf = self.pg, self.surface
        surf.fill(_BG)
        self._grid()
        task = env.task
        if hasattr(task, "target"):
            t = task.target
            self._pose_arrow(float(t.x), float(t.y), float(t.theta), _REF_POINT, 30.0 / self.scale)
        elif len(self._ref_pts) > 1:
            pts = self._pxs(self._ref_pts)
            pg.draw.lines(
                surf, _REF, bool(getattr(getattr(task, "path", None), "closed", False)), pts, 2
            )
        if len(env.trail) > 1:
            pg.draw.lines(surf, _TRAIL, False, self._pxs(env.trail), 2)
        info = env.last_info
        if info is not None and not hasattr(task, "target"):
            rx, ry, _ = info["measurement"]["reference"]["pose"]
            pg.draw.circle(surf, _REF_POINT, self._px(float(rx), float(ry)), 6)
        self._robot(x, y, th)
        slip = self._slip(x, y, th)
        err = math.nan if info is None else info["position_error"]
        lines = [f"t = {env.time:6.2f} s   error = {err:.3f} m"]
        if slip is not None:
            lines.append(f"lateral slip = {slip:+.4f} m/s")
        self._text(lines)

    def render(self, mode: str) -> np.ndarray | None:
        """Draw a frame; ``"rgb_array"`` returns it as ``(H, W, 3)`` uint8, ``"human"`` shows it."""
        if mode not in ("rgb_array", "human"):
            raise ValueError(f"render mode must be 'rgb_array' or 'human', got {mode!r}")
        self.draw()
        if mode == "rgb_array":
            raw = self.pg.image.tobytes(self.surface, "RGB")
            w, h = self.size
            return np.frombuffer(raw, dtype=np.uint8).reshape(h, w, 3).copy()
        pg = self.pg
        if self.window is None:
            try:
                pg.display.init()
                self.window = pg.display.set_mode(self.size)
            except pg.error as exc:
                raise RuntimeError(
                    f"cannot open a window ({exc}); on a machine without a display render "
                    "with render_mode='rgb_array' (nh-envs play --video out.gif), or set "
                    "SDL_VIDEODRIVER=dummy"
                ) from exc
            pg.display.set_caption("nh-envs")
            self.clock = pg.time.Clock()
        pg.event.pump()
        self.window.blit(self.surface, (0, 0))
        pg.display.flip()
        self.clock.tick(float(self.env.metadata.get("render_fps", 50)))
        return None

    def close(self) -> None:
        if self.window is not None:
            self.pg.display.quit()
            self.window = None
