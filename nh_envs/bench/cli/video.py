"""Writing rendered frames to a video file: a GIF through Pillow, an MP4 through ffmpeg.

The ffmpeg program is the one the ``imageio-ffmpeg`` wheel ships (``pip install
'nh-envs[render]'``; no system ffmpeg needed), else an ``ffmpeg`` on ``PATH``. A
:class:`VideoWriter` checks all of that when it is made, before the episode runs; an MP4's
frames are piped to ffmpeg as they come (a GIF's are kept until :meth:`VideoWriter.close`).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
from typing import Any

import numpy as np

from .errors import EXIT_FAILURE, CLIError, one_line

__all__ = ["VIDEO_EXTENSIONS", "VideoWriter", "ffmpeg_exe", "write_video"]

VIDEO_EXTENSIONS = (".gif", ".mp4")
_RENDER_HINT = "pip install 'nh-envs[render]'"


def ffmpeg_exe() -> str:
    """The ffmpeg program: imageio-ffmpeg's own binary, else ``ffmpeg`` on ``PATH``."""
    try:
        import imageio_ffmpeg
    except ImportError:
        found = shutil.which("ffmpeg")
        if found is None:
            raise CLIError(
                f"writing an .mp4 needs imageio-ffmpeg (it ships an ffmpeg binary): "
                f"{_RENDER_HINT}; or write a .gif (--video out.gif)",
                status=EXIT_FAILURE,
            ) from None
        return found
    try:
        return str(imageio_ffmpeg.get_ffmpeg_exe())
    except RuntimeError as exc:  # no binary for this platform and none on PATH
        raise CLIError(
            f"imageio-ffmpeg found no ffmpeg program ({one_line(str(exc))}); install ffmpeg "
            "or write a .gif (--video out.gif)",
            status=EXIT_FAILURE,
        ) from None


def _check_path(path: str) -> str:
    ext = os.path.splitext(path)[1].lower()
    if ext not in VIDEO_EXTENSIONS:
        raise CLIError(f"--video must end in .gif or .mp4, got {path!r}")
    if os.path.isdir(path):
        raise CLIError(f"--video {path} is a directory, not a file")
    parent = os.path.dirname(os.path.abspath(path))
    while not os.path.lexists(parent) and os.path.dirname(parent) != parent:
        parent = os.path.dirname(parent)
    if not os.path.isdir(parent) or not os.access(parent, os.W_OK | os.X_OK):
        raise CLIError(f"--video {path}: cannot write there ({parent} is not a writable folder)")
    return ext


class VideoWriter:
    """Frames (RGB ``(H, W, 3)`` uint8 arrays) to ``path`` (``.gif`` or ``.mp4``) at ``fps``.

    Making one checks the path and the writer (Pillow or ffmpeg); :meth:`add` takes a frame,
    :meth:`close` finishes the file and returns the frame count, :meth:`abort` drops it.
    """

    def __init__(self, path: str, fps: float) -> None:
        self.path = path
        self.fps = float(fps)
        self.ext = _check_path(path)
        self.frames: list[np.ndarray] = []  # a GIF's, until close()
        self.count = 0
        self._proc: subprocess.Popen[bytes] | None = None
        self._log: Any = None
        self._shape: tuple[int, ...] | None = None
        if self.ext == ".gif":
            try:
                import PIL.Image  # noqa: F401
            except ImportError:
                raise CLIError(
                    "writing a .gif needs Pillow: pip install 'nh-envs[plots]'",
                    status=EXIT_FAILURE,
                ) from None
            self._ffmpeg = ""
        else:
            self._ffmpeg = ffmpeg_exe()

    def _start(self, h: int, w: int) -> None:
        os.makedirs(os.path.dirname(os.path.abspath(self.path)), exist_ok=True)
        cmd = [
            self._ffmpeg,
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
            f"{self.fps:g}",
            "-i",
            "-",
            "-pix_fmt",
            "yuv420p",
            "-vf",
            "pad=ceil(iw/2)*2:ceil(ih/2)*2",
            self.path,
        ]
        self._log = tempfile.TemporaryFile()
        self._proc = subprocess.Popen(
            cmd, stdin=subprocess.PIPE, stdout=subprocess.DEVNULL, stderr=self._log
        )

    def _failed(self, what: str) -> CLIError:
        msg = ""
        if self._log is not None:
            self._log.seek(0)
            msg = one_line(self._log.read().decode(errors="replace"))[-500:]
        return CLIError(f"ffmpeg failed {what} {self.path}: {msg or 'no message'}", EXIT_FAILURE)

    def add(self, frame: Any) -> None:
        img = np.ascontiguousarray(frame, dtype=np.uint8)
        if img.ndim != 3 or img.shape[2] != 3:
            raise ValueError(f"a video frame must be an (H, W, 3) RGB array, got {img.shape}")
        if self._shape is None:
            self._shape = img.shape
        elif img.shape != self._shape:
            raise ValueError(f"video frames change size: {self._shape} then {img.shape}")
        self.count += 1
        if self.ext == ".gif":
            self.frames.append(img)
            return
        if self._proc is None:
            self._start(img.shape[0], img.shape[1])
        assert self._proc is not None and self._proc.stdin is not None
        try:
            self._proc.stdin.write(img.tobytes())
        except BrokenPipeError:  # ffmpeg has quit: say why
            self._proc.wait()
            raise self._failed("writing") from None

    def close(self) -> int:
        """Finish the file; the number of frames written."""
        if self.count == 0:
            raise CLIError("no frames were rendered", EXIT_FAILURE)
        if self.ext == ".gif":
            self._write_gif()
            return self.count
        assert self._proc is not None and self._proc.stdin is not None
        try:
            self._proc.stdin.close()
        except BrokenPipeError:
            pass
        status = self._proc.wait()
        try:
            if status != 0:
                raise self._failed("finishing")
        finally:
            self._log.close()
        return self.count

    def abort(self) -> None:
        """Stop ffmpeg and remove the unfinished file (nothing to do for a GIF)."""
        if self._proc is None:
            return
        self._proc.kill()
        self._proc.wait()
        if self._proc.stdin is not None:
            try:
                self._proc.stdin.close()
            except OSError:
                pass
        self._log.close()
        if os.path.isfile(self.path):
            os.remove(self.path)

    def _write_gif(self) -> None:
        from PIL import Image

        os.makedirs(os.path.dirname(os.path.abspath(self.path)), exist_ok=True)
        imgs = [Image.fromarray(f) for f in self.frames]
        imgs[0].save(
            self.path,
            save_all=True,
            append_images=imgs[1:],
            duration=max(1, int(round(1000.0 / self.fps))),
            loop=0,
        )


def write_video(frames: list[Any], path: str, fps: float) -> None:
    """``frames`` (RGB arrays) to ``path`` (``.gif`` or ``.mp4``) at ``fps`` frames per second."""
    writer = VideoWriter(path, fps)
    try:
        for f in frames:
            writer.add(f)
        writer.close()
    except BaseException:
        writer.abort()
        raise
