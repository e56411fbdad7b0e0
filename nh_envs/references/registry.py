"""The registry of built-in references: :data:`REFERENCES` and :func:`make_reference`.

docs/models.md, section "References". Built-ins by name, with keyword parameters as they come
from JSON configs (lists where pairs are expected); :meth:`Reference.params
<nh_envs.references.base.Reference.params>` gives them back, so
``make_reference(name, **ref.params()) == ref``.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from ..errors import unexpected_kwargs
from .base import Reference
from .curves import Circle, Line, Sine, VerticalLine
from .lemniscates import FigureEight, Lemniscate
from .spline import RandomSpline

__all__ = ["REFERENCES", "make_reference"]


REFERENCES: dict[str, type[Reference]] = {
    "circle": Circle,
    "line": Line,
    "lemniscate": Lemniscate,
    "figure_eight": FigureEight,
    "sine": Sine,
    "random_spline": RandomSpline,
    "vertical_line": VerticalLine,
}


def _init_kwargs(cls: type) -> list[str]:
    """The constructor keywords of a built-in (its ``init`` dataclass fields)."""
    return [f.name for f in dataclasses.fields(cls) if f.init]


def _json_to_py(value: Any) -> Any:
    return tuple(value) if isinstance(value, list) else value


def make_reference(name_or_obj: str | Reference, **kwargs: Any) -> Reference:
    """A built-in reference by name with keyword parameters, or a :class:`Reference` as is.

    Unknown name -> ``ValueError`` listing the names; unknown keyword -> ``TypeError``
    naming it with the valid ones; invalid value -> ``ValueError`` naming the field. Lists
    are accepted where pairs are expected (JSON configs).
    """
    if isinstance(name_or_obj, Reference):
        if kwargs:
            raise TypeError(
                f"make_reference got a {type(name_or_obj).__name__} instance and keyword "
                f"arguments {sorted(kwargs)}; pass one or the other"
            )
        return name_or_obj
    if not isinstance(name_or_obj, str):
        raise TypeError(
            f"reference must be a name or a Reference, got {type(name_or_obj).__name__}"
        )
    try:
        cls = REFERENCES[name_or_obj]
    except KeyError:
        raise ValueError(
            f"unknown reference {name_or_obj!r}; choose one of {sorted(REFERENCES)} "
            "or pass a Reference"
        ) from None
    valid = sorted(_init_kwargs(cls))
    unknown = [k for k in kwargs if k not in valid]
    if unknown:
        raise unexpected_kwargs(f"reference {name_or_obj!r}", unknown, f"valid: {valid}")
    return cls(**{k: _json_to_py(v) for k, v in kwargs.items()})
