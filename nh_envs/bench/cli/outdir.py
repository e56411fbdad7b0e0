"""``--out DIR``, checked before any work starts (``nh-envs bench``; ``nh-envs train`` checks its
own in ``agents.cli``).

:func:`check_out_dir` refuses an ``--out`` that is a file, one that cannot be created or written,
and a non-empty directory unless ``--overwrite`` is given: the refusal names the files in the
way (those the command writes that are there, else the directory's entries). With
``--overwrite`` the command replaces its own files and leaves every other file alone.
"""

from __future__ import annotations

import os
from collections.abc import Sequence

from .errors import CLIError

__all__ = ["check_out_dir", "listing"]


def listing(names: Sequence[str], most: int = 6) -> str:
    """``a, b, c and 4 more``: the first ``most`` names."""
    shown = ", ".join(names[:most])
    return shown + (f" and {len(names) - most} more" if len(names) > most else "")


def _writable_ancestor(path: str, option: str, out: str) -> None:
    """The nearest existing ancestor of a directory to create is a writable directory."""
    parent = os.path.dirname(path)
    while not os.path.lexists(parent) and os.path.dirname(parent) != parent:
        parent = os.path.dirname(parent)
    if not os.path.isdir(parent):
        raise CLIError(f"{option} {out}: cannot create it, {parent} is a file, not a directory")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise CLIError(f"{option} {out}: cannot create it, {parent} is not writable")


def check_out_dir(
    out: str, files: Sequence[str], *, overwrite: bool, option: str = "--out"
) -> None:
    """Refuse ``out`` before any work (module docstring); ``files`` are the paths the command
    writes, relative to ``out`` (``plots/x.png``)."""
    path = os.path.abspath(out)
    if os.path.lexists(path) and not os.path.isdir(path):
        raise CLIError(f"{option} {out} is a file, not a directory; choose another {option}")
    if not os.path.isdir(path):
        _writable_ancestor(path, option, out)
        return
    if not os.access(path, os.W_OK | os.X_OK):
        raise CLIError(f"{option} {out}: the directory is not writable")
    for rel in files:  # a directory where a file goes, or a file where a directory goes
        parts = rel.split("/")
        for i in range(1, len(parts)):
            sub = os.path.join(path, *parts[:i])
            if os.path.lexists(sub) and not os.path.isdir(sub):
                raise CLIError(f"{option} {out}: {sub} is in the way (a file, not a directory)")
        if os.path.isdir(os.path.join(path, *parts)):
            raise CLIError(f"{option} {out}: {os.path.join(out, rel)} is a directory, not a file")
    entries = sorted(os.listdir(path))
    if not entries or overwrite:
        return
    mine = [rel for rel in files if os.path.lexists(os.path.join(path, *rel.split("/")))]
    if mine:
        raise CLIError(
            f"{option} {out} already holds {listing(mine)} (files this command writes); "
            f"pass --overwrite to replace them (other files are kept) or choose another {option}"
        )
    raise CLIError(
        f"{option} {out} is not empty (it holds {listing(entries)}); pass --overwrite to write "
        f"into it (its files are kept) or choose another {option}"
    )
