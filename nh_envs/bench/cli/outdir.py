"""``--out DIR``, checked before any work starts (``nh-envs bench``; ``nh-envs train`` applies
the same :func:`nh_envs.validation.output_dir` in ``agents.training.cli``).

:func:`check_out_dir` refuses an ``--out`` that is a file, one that cannot be created or written,
and a non-empty directory unless ``--overwrite`` is given: the refusal names the files in the
way (those the command writes that are there, else the directory's entries). With
``--overwrite`` the command replaces its own files and leaves every other file alone.
"""

from __future__ import annotations

from collections.abc import Sequence

from ...validation import output_dir
from .errors import CLIError

__all__ = ["check_out_dir"]


def check_out_dir(
    out: str, files: Sequence[str], *, overwrite: bool, option: str = "--out"
) -> None:
    """Refuse ``out`` before any work (:func:`nh_envs.validation.output_dir`, the rule
    ``nh-envs train`` applies too); ``files`` are the paths the command writes, relative to
    ``out`` (``plots/x.png``)."""
    try:
        output_dir(out, files, overwrite=overwrite, option=option)
    except ValueError as exc:
        raise CLIError(str(exc)) from None
