"""Reading a data file: a ``.yaml``, ``.yml`` or ``.json`` file into plain Python values.

:func:`read_data` parses one file (YAML with ``yaml.safe_load``, so a file builds no object
of its own; JSON with :mod:`json`); :func:`read_mapping` also requires a mapping at the top
level. Every failure raises one error that names the file: ``FileNotFoundError`` for a missing
file; :class:`DataFileError` (a ``ValueError``) for another suffix, bad syntax (``invalid
YAML (...)``, ``invalid JSON (...)``) or, from :func:`read_mapping`, a top level that is not a
mapping. An empty YAML file reads as ``{}``. PyYAML is imported when a YAML file is read; without it the ``ImportError``
names the ``rl`` extra. This module imports the standard library only.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from typing import Any

__all__ = ["DATA_SUFFIXES", "DataFileError", "read_data", "read_mapping"]

#: the file suffixes :func:`read_data` reads
DATA_SUFFIXES = (".yaml", ".yml", ".json")


class DataFileError(ValueError):
    """A data file that cannot be read as one: its suffix, its syntax or its top level (the
    message names the file)."""


def read_data(path: str | os.PathLike[str], what: str = "file") -> Any:
    """The parsed contents of ``path`` (module docstring); ``what`` names the file in errors
    (``"config"``, ``"suite file"``: ``config a.yaml: invalid YAML (...)``)."""
    p = os.fspath(path)
    if not os.path.isfile(p):
        raise FileNotFoundError(f"{what} {p!r} does not exist")
    suffix = os.path.splitext(p)[1].lower()
    if suffix not in DATA_SUFFIXES:
        raise DataFileError(f"{what} {p!r} must end in .json, .yaml or .yml")
    with open(p, encoding="utf-8") as fh:
        text = fh.read()
    if suffix == ".json":
        try:
            return json.loads(text)
        except json.JSONDecodeError as exc:
            raise DataFileError(f"{what} {p}: invalid JSON ({exc})") from None
    try:
        import yaml
    except ImportError as exc:
        raise ImportError(
            f"{what} {p}: YAML files need PyYAML: "
            "pip install 'nh-envs[rl]' (or pip install pyyaml)",
            name="yaml",
        ) from exc
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise DataFileError(f"{what} {p}: invalid YAML ({' '.join(str(exc).split())})") from None
    return {} if data is None else data


def read_mapping(path: str | os.PathLike[str], what: str = "file") -> dict[str, Any]:
    """:func:`read_data` of ``path``, which must hold a mapping at its top level."""
    data = read_data(path, what)
    if not isinstance(data, Mapping):
        raise DataFileError(
            f"{what} {os.fspath(path)}: expected a mapping of keys, got {type(data).__name__}"
        )
    return dict(data)
