"""Helpers of the generated pages: imports that survive module moves, Markdown tables, docstrings."""

from __future__ import annotations

import importlib
import inspect
import re
import warnings
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from nh_docs_rst import rst_problems

ROOT = Path(__file__).resolve().parents[2]
#: the id prefix of nh-envs' registered environments
ENV_PREFIX = "nh_envs/"


# -- small helpers --------------------------------------------------------------------------
def _import_first(*names: str) -> Any:
    """The first of the modules ``names`` that imports without a DeprecationWarning (the core
    refactor moves modules, e.g. ``nh_envs.config`` -> ``nh_envs.sim.config``, and keeps the
    old path as a deprecated alias), else the first that imports at all."""
    fallback = None
    for name in names:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                mod = importlib.import_module(name)
            except ImportError:
                continue
        if not any(issubclass(w.category, DeprecationWarning) for w in caught):
            return mod
        fallback = fallback or mod
    if fallback is None:
        raise ImportError(f"none of {names} can be imported")
    return fallback


def slug(env_id: str) -> str:
    """The page name of an env id: ``nh_envs/Tracking-v0`` -> ``Tracking-v0``."""
    return env_id.split("/", 1)[-1]


def env_ids() -> list[str]:
    """Every registered id of nh-envs, in registration order."""
    import gymnasium as gym

    import nh_envs  # noqa: F401  (registers the ids)

    return [i for i in gym.registry if i.startswith(ENV_PREFIX)]


def _cell(text: Any) -> str:
    """A Markdown table cell: one line, pipes escaped."""
    s = " ".join(str(text).split())
    return s.replace("|", "\\|")


def _code(value: Any) -> str:
    return "`" + _cell(repr(value) if not isinstance(value, str) else repr(value)) + "`"


def _table(header: Iterable[str], rows: Iterable[Iterable[Any]]) -> str:
    header = list(header)
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(_cell(c) for c in row) + " |" for row in rows]
    return "\n".join(out) + "\n"


def _docstring(obj: Any) -> str:
    return inspect.cleandoc(obj.__doc__ or "")


def _md(text: str) -> str:
    """Inline reStructuredText of a docstring as MyST Markdown: ``:role:`x``` -> ``{py:role}`x```,
    double backquotes -> single ones."""
    text = re.sub(r":(?:py:)?(\w+):`([^`]+)`", r"{py:\1}`\2`", text)
    return re.sub(r"``([^`]+)``", r"`\1`", text)


def _rst(text: str) -> str:
    """reStructuredText (a docstring) inside a MyST page; shown verbatim if it is not valid
    (its module's API page lists it in docs/docstring_debt.txt)."""
    text = text.strip()
    if rst_problems(text):
        return "```text\n" + text + "\n```\n"
    return "```{eval-rst}\n" + text + "\n```\n"
