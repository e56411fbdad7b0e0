"""What every ``nh-envs`` command shares: the user-error type, env and display checks, JSON
kwargs, loading the named policies and a progress bar."""

from __future__ import annotations

import json
import os
import sys
from collections.abc import Callable
from typing import Any, TypeVar

from .errors import EXIT_FAILURE, CLIError, one_line

__all__ = [
    "CLIError",
    "progress_bar",
    "parse_env_kwargs",
    "check_env_id",
    "check_display",
    "load_policies",
]

T = TypeVar("T")


class _NullBar:
    def update(self, n: int = 1) -> None:
        pass

    def close(self) -> None:
        pass


def progress_bar(total: int, desc: str, unit: str) -> Any:
    """A tqdm bar on stderr (or a silent stand-in without tqdm, or when total is 0)."""
    try:
        from tqdm.auto import tqdm
    except ImportError:  # tqdm ships with the [rl] extra
        tqdm = None
    if tqdm is None or total <= 0:
        return _NullBar()
    return tqdm(total=total, desc=desc, unit=unit, file=sys.stderr, dynamic_ncols=True)


def parse_env_kwargs(text: str | None) -> dict[str, Any]:
    """``--env-kwargs``: a JSON object, or the path of a file holding one."""
    if not text:
        return {}
    source = "--env-kwargs"
    if os.path.isfile(text):
        source = f"--env-kwargs file {text}"
        with open(text, encoding="utf-8") as fh:
            text = fh.read()
    elif text.endswith(".json"):
        raise CLIError(f"--env-kwargs: no such file {text!r} (give a JSON object or a .json file)")
    try:
        kw = json.loads(text)
    except json.JSONDecodeError as exc:
        raise CLIError(
            f"{source} is not valid JSON ({exc.msg} at char {exc.pos}): "
            f'{text!r}; example: \'{{"plant": "flexible", "epsilon": 1e-3}}\''
        ) from None
    if not isinstance(kw, dict):
        raise CLIError(f"{source} must be a JSON object, got {type(kw).__name__}: {text!r}")
    return kw


def check_env_id(env_id: str) -> None:
    """A registered id, else a :class:`CLIError` listing them."""
    import gymnasium as gym

    import nh_envs  # noqa: F401

    if env_id not in gym.registry:
        known = sorted(k for k in gym.registry if k.startswith("nh_envs/"))
        raise CLIError(f"unknown env id {env_id!r}; choose one of {known} (see nh-envs list)")


def check_display(what: str) -> None:
    """Before a ``render_mode="human"`` run: a :class:`CLIError` (exit 1) on a Linux or BSD
    machine without a display. ``SDL_VIDEODRIVER`` set (``dummy``, ``offscreen``, ``x11``...)
    is the user's choice and passes; macOS and Windows always have a display."""
    if sys.platform in ("darwin", "win32", "cygwin") or os.environ.get("SDL_VIDEODRIVER"):
        return
    if os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"):
        return
    raise CLIError(
        f"{what} opens a window, but there is no display (DISPLAY and WAYLAND_DISPLAY are "
        "unset); write a video instead (nh-envs play --video out.mp4), or set "
        "SDL_VIDEODRIVER=dummy to render without a window",
        status=EXIT_FAILURE,
    )


#: what loading a policy may raise for a bad name or file: passed on as they are
_EXPECTED = (CLIError, ValueError, TypeError, KeyError, OSError, ImportError)


def load_policies(option: str, value: str, load: Callable[[], T]) -> T:
    """``load()`` (resolving the policies of ``option value``); an exception of a kind a bad
    name or file does not raise (an ``AttributeError`` of a malformed card, say) becomes one
    :class:`CLIError` naming the option, the value and the exception."""
    try:
        return load()
    except _EXPECTED:
        raise
    except Exception as exc:
        raise CLIError(
            f"{option} {value}: cannot load it ({type(exc).__name__}: {one_line(str(exc))})"
        ) from exc
