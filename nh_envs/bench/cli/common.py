"""What every ``nh-envs`` command shares: the user-error type, env checks, JSON kwargs and a
progress bar."""

from __future__ import annotations

import json
import os
import sys
from typing import Any

__all__ = ["CLIError", "progress_bar", "parse_env_kwargs", "check_env_id"]


class CLIError(Exception):
    """A user error: printed as one line, exit status 2."""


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
    if os.path.isfile(text):
        with open(text, encoding="utf-8") as fh:
            text = fh.read()
    try:
        kw = json.loads(text)
    except json.JSONDecodeError as exc:
        raise CLIError(
            f"--env-kwargs is not valid JSON ({exc.msg} at char {exc.pos}): "
            f'{text!r}; example: \'{{"plant": "flexible", "epsilon": 1e-3}}\''
        ) from None
    if not isinstance(kw, dict):
        raise CLIError(f"--env-kwargs must be a JSON object, got {type(kw).__name__}: {text!r}")
    return kw


def check_env_id(env_id: str) -> None:
    """A registered id, else a :class:`CLIError` listing them."""
    import gymnasium as gym

    import nh_envs  # noqa: F401

    if env_id not in gym.registry:
        known = sorted(k for k in gym.registry if k.startswith("nh_envs/"))
        raise CLIError(f"unknown env id {env_id!r}; choose one of {known} (see nh-envs list)")
