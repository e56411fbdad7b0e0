"""Writing rendered frames to a video file: a GIF through Pillow, an MP4 through ffmpeg."""

from __future__ import annotations

import os
import shutil
import subprocess
from typing import Any

from .common import CLIError

__all__ = ["VIDEO_EXTENSIONS", "write_video"]

VIDEO_EXTENSIONS = (".gif", ".mp4")


def _write_gif(frames: list[Any], path: str, fps: float) -> None:
    import numpy as np

    try:
        from PIL import Image
    except ImportError as exc:
        raise CLIError("writing a .gif needs Pillow: pip install 'nh-envs[plots]'") from exc
    imgs = [Image.fromarray(np.asarray(f, dtype=np.uint8)) for f in frames]
    imgs[0].save(
        path,
        save_all=True,
        append_images=imgs[1:],
        duration=max(1, int(round(1000.0 / fps))),
        loop=0,
    )


def _write_mp4(frames: list[Any], path: str, fps: float) -> None:
    import numpy as np

    ffmpeg = shutil.which("ffmpeg")
    if ffmpeg is None:
        raise CLIError(
            "writing an .mp4 needs the ffmpeg program on PATH; install ffmpeg or "
            "write a .gif instead (--video out.gif)"
        )
    h, w = np.asarray(frames[0]).shape[:2]
    cmd = [
        ffmpeg,
        "-y",
        "-loglevel",
        "error",
        "-f",
        "rawvideo",
        "-pix_fmt",
        "rgb24",
        "-s",
        f"{w}x{h}",
        "-r",
        f"{fps:g}",
        "-i",
        "-",
        "-pix_fmt",
        "yuv420p",
        "-vf",
        "pad=ceil(iw/2)*2:ceil(ih/2)*2",
        path,
    ]
    proc = subprocess.Popen(cmd, stdin=subprocess.PIPE)
    assert proc.stdin is not None
    for f in frames:
        proc.stdin.write(np.ascontiguousarray(f, dtype=np.uint8).tobytes())
    proc.stdin.close()
    if proc.wait() != 0:
        raise CLIError(f"ffmpeg failed writing {path!r}")


def write_video(frames: list[Any], path: str, fps: float) -> None:
    """``frames`` (RGB arrays) to ``path`` (``.gif`` or ``.mp4``) at ``fps`` frames per second."""
    if not frames:
        raise CLIError("no frames were rendered")
    ext = os.path.splitext(path)[1].lower()
    if ext not in VIDEO_EXTENSIONS:
        raise CLIError(f"--video must end in .gif or .mp4, got {path!r}")
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    (_write_gif if ext == ".gif" else _write_mp4)(frames, path, fps)
