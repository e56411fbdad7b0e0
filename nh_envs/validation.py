"""One validation module for every dataclass, kwarg parser, reset option and gain of nh-envs.

Every checker takes the *name* of the input first, so an error message always says which input
was wrong, what it must be and what it got::

    >>> positive("dt", 0.0)
    Traceback (most recent call last):
    ...
    ValueError: dt must be > 0, got 0.0

Types are strict: ``bool``, ``str``, ``None`` and complex numbers are not real numbers (a
numeric string such as ``"0.1"`` is refused, not converted). A wrong *type* raises
:class:`InvalidTypeError`, which is both a ``TypeError`` and a ``ValueError`` (so callers that
catch either see it); a wrong *value* raises ``ValueError``.
"""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Iterable, Mapping, Sequence
from numbers import Real
from typing import TYPE_CHECKING, Any, TypeVar

import numpy as np

__all__ = [
    "InvalidTypeError",
    "is_real",
    "real",
    "positive",
    "nonneg",
    "integer",
    "boolean",
    "reals",
    "pair",
    "triple",
    "real_array",
    "choice",
    "known_keys",
    "real_fields",
    "value_from",
    "output_dir",
    "file_name",
]

if TYPE_CHECKING:
    from _typeshed import DataclassInstance

_V = TypeVar("_V", bound="DataclassInstance")

#: characters that some filesystem refuses in a file name (POSIX: '/', NUL; Windows: the rest)
_NOT_IN_FILE_NAMES = frozenset('/\\:*?"<>|')


class InvalidTypeError(TypeError, ValueError):
    """An input of the wrong type (a ``TypeError`` and a ``ValueError`` at once)."""


def is_real(value: Any) -> bool:
    """A real number: int, float or a numpy real scalar, but not a bool (nor a string)."""
    return isinstance(value, (Real, np.integer, np.floating)) and not isinstance(
        value, (bool, np.bool_)
    )


def _bounds_rule(lo: float | None, hi: float | None, lo_open: bool, hi_open: bool) -> str:
    parts = []
    if lo is not None:
        parts.append(f"{'>' if lo_open else '>='} {lo:g}")
    if hi is not None:
        parts.append(f"{'<' if hi_open else '<='} {hi:g}")
    return " and ".join(parts)


def real(
    name: str,
    value: Any,
    *,
    lo: float | None = None,
    hi: float | None = None,
    lo_open: bool = False,
    hi_open: bool = False,
    finite: bool = True,
    unit: str = "",
) -> float:
    """``value`` as a float: a real number (finite unless ``finite=False``) within the bounds."""
    u = f" [{unit}]" if unit else ""
    if not is_real(value):
        raise InvalidTypeError(f"{name} must be a real number{u}, got {value!r}")
    v = float(value)
    if math.isnan(v) or (finite and not math.isfinite(v)):
        raise ValueError(f"{name} must be a finite number{u}, got {value!r}")
    if (lo is not None and (v < lo or (lo_open and v == lo))) or (
        hi is not None and (v > hi or (hi_open and v == hi))
    ):
        raise ValueError(
            f"{name} must be {_bounds_rule(lo, hi, lo_open, hi_open)}{u}, got {value!r}"
        )
    return v


def positive(name: str, value: Any, *, unit: str = "", hi: float | None = None) -> float:
    """A finite real number > 0 (and <= ``hi`` if given)."""
    return real(name, value, lo=0.0, lo_open=True, hi=hi, unit=unit)


def nonneg(name: str, value: Any, *, unit: str = "", hi: float | None = None) -> float:
    """A finite real number >= 0 (and <= ``hi`` if given)."""
    return real(name, value, lo=0.0, hi=hi, unit=unit)


def integer(name: str, value: Any, *, lo: int | None = None, hi: int | None = None) -> int:
    """An integer (Python or numpy; not a bool, not a float) within ``[lo, hi]``."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise InvalidTypeError(f"{name} must be an integer, got {value!r}")
    v = int(value)
    if (lo is not None and v < lo) or (hi is not None and v > hi):
        raise ValueError(f"{name} must be an integer {_bounds_rule(lo, hi, False, False)}, got {v}")
    return v


def boolean(name: str, value: Any) -> bool:
    """A bool (Python or numpy); strings such as ``"false"`` and numbers are refused."""
    if not isinstance(value, (bool, np.bool_)):
        raise InvalidTypeError(f"{name} must be a bool (True or False), got {value!r}")
    return bool(value)


def reals(
    name: str,
    value: Any,
    n: int | None = None,
    *,
    broadcast: bool = False,
    lo: float | None = None,
    hi: float | None = None,
    lo_open: bool = False,
    what: str = "",
) -> tuple[float, ...]:
    """A sequence of ``n`` real numbers (any length if ``n`` is None) as a tuple of floats.

    ``broadcast=True`` also accepts one number, repeated ``n`` times. ``what`` names the
    entries in the message (e.g. ``"(x, y, θ)"``).
    """
    label = f"{n} " if n is not None else ""
    desc = f"{label}finite numbers{(' ' + what) if what else ''}"
    if broadcast and is_real(value):
        items: list[Any] = [value] * (n or 1)
    elif isinstance(value, np.ndarray):
        items = list(value.reshape(-1)) if value.ndim <= 1 else [value]
    elif isinstance(value, Sequence) and not isinstance(value, (str, bytes)):
        items = list(value)
    else:
        one = " (or one number)" if broadcast else ""
        raise InvalidTypeError(f"{name} must be a sequence of {desc}{one}, got {value!r}")
    if n is not None and len(items) != n:
        raise ValueError(f"{name} must be {desc}, got {value!r}")
    out = tuple(real(f"{name}[{i}]", x, lo=lo, hi=hi, lo_open=lo_open) for i, x in enumerate(items))
    return out


def pair(name: str, value: Any, **kw: Any) -> tuple[float, float]:
    """Two real numbers (see :func:`reals`)."""
    a, b = reals(name, value, 2, **kw)
    return a, b


def triple(name: str, value: Any, **kw: Any) -> tuple[float, float, float]:
    """Three real numbers (see :func:`reals`)."""
    a, b, c = reals(name, value, 3, **kw)
    return a, b, c


def real_array(
    name: str, value: Any, shape: tuple[int, ...] | None = None, *, what: str = ""
) -> np.ndarray:
    """An array of finite real numbers of ``shape`` (any shape if None), as a float64 array.

    Accepts numpy arrays of an integer or floating dtype, array-likes with ``__array__`` of
    those, and (nested) lists or tuples whose entries are all real numbers (:func:`is_real`).
    Bools, complex numbers, strings, ``None`` and object arrays are refused
    (:class:`InvalidTypeError`); a wrong shape or a non-finite entry raises ``ValueError``.
    ``what`` describes the entries in the message (e.g. ``"(τR, τL)"``).
    """
    w = f" {what}" if what else ""
    kind = f"an array of real numbers{w}"
    if isinstance(value, (list, tuple)):
        stack: list[Any] = [value]
        while stack:  # every leaf a real number, every nested array of a real dtype
            item = stack.pop()
            if isinstance(item, (list, tuple)):
                stack.extend(item)
            elif isinstance(item, np.ndarray) and item.dtype.kind in "iuf":
                continue
            elif not is_real(item):
                raise InvalidTypeError(f"{name} must be {kind}, got an entry {item!r} in {value!r}")
        try:
            arr = np.asarray(value, dtype=float)
        except ValueError:  # ragged
            raise InvalidTypeError(f"{name} must be {kind} (not ragged), got {value!r}") from None
    elif isinstance(value, np.ndarray) or (
        hasattr(value, "__array__") and not isinstance(value, (str, bytes, Mapping))
    ):
        arr = np.asarray(value)
        if arr.dtype.kind not in "iuf":
            raise InvalidTypeError(
                f"{name} must be {kind} (not bool, complex, strings or objects), "
                f"got dtype {arr.dtype}: {value!r}"
            )
        arr = arr.astype(float)
    else:
        raise InvalidTypeError(f"{name} must be {kind}, got {value!r}")
    if shape is not None and arr.shape != tuple(shape):
        raise ValueError(f"{name} must have shape {tuple(shape)}{w}, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return arr


def choice(name: str, value: Any, options: Iterable[str]) -> str:
    """One of ``options`` (strings); anything else names the valid choices."""
    opts = list(options)
    if not isinstance(value, str):
        raise InvalidTypeError(f"{name} must be one of {opts}, got {value!r}")
    if value not in opts:
        raise ValueError(f"unknown {name} {value!r}; choose one of {opts}")
    return value


def known_keys(name: str, value: Any, valid: Iterable[str]) -> dict[str, Any]:
    """A mapping whose keys are all in ``valid`` (unknown keys raise ``TypeError``)."""
    if not isinstance(value, Mapping):
        raise InvalidTypeError(f"{name} must be a dict, got {value!r}")
    keys = list(valid)
    unknown = sorted(str(k) for k in set(value) - set(keys))
    if unknown:
        raise TypeError(f"{name} got unknown key(s) {unknown}; valid: {keys}")
    return dict(value)


def real_fields(
    obj: Any,
    *,
    positive_only: bool = False,
    nonneg_only: bool = False,
    skip: Iterable[str] = (),
    optional: bool = True,
) -> None:
    """Check every field of a dataclass instance as a real number, naming ``Class.field``.

    ``positive_only`` / ``nonneg_only`` add the bound; ``None`` is allowed when ``optional``;
    fields in ``skip`` are left to the caller.
    """
    owner = type(obj).__name__
    skipped = set(skip)
    for f in dataclasses.fields(obj):
        if f.name in skipped:
            continue
        v = getattr(obj, f.name)
        if v is None and optional:
            continue
        label = f"{owner}.{f.name}"
        if positive_only:
            positive(label, v)
        elif nonneg_only:
            nonneg(label, v)
        else:
            real(label, v)


def value_from(cls: type[_V], source: Any, **given: Any) -> _V:
    """The dataclass ``cls`` of ``given`` and, for its other fields, ``source``'s attributes of
    the same names: a command's parsed options (an ``argparse.Namespace``) as a value, which
    ``__post_init__`` then checks. A field neither given nor on ``source`` raises
    ``AttributeError`` naming both."""
    kw = dict(given)
    for f in dataclasses.fields(cls):
        if f.init and f.name not in kw:
            if not hasattr(source, f.name):
                raise AttributeError(
                    f"{cls.__name__}.{f.name} is neither given nor an attribute of {source!r}"
                )
            kw[f.name] = getattr(source, f.name)
    return cls(**kw)


def _listing(names: Sequence[str], most: int = 6) -> str:
    """``a, b, c and 4 more``: the first ``most`` names."""
    shown = ", ".join(names[:most])
    return shown + (f" and {len(names) - most} more" if len(names) > most else "")


def output_dir(
    out: str,
    files: Sequence[str],
    *,
    overwrite: bool,
    option: str = "--out",
    writer: str = "this command",
) -> None:
    """Check an output directory before any work: a ``ValueError`` if ``out`` is a file, cannot
    be created or written, or is non-empty without ``overwrite`` (naming the ``files`` of the
    command that are there, else the directory's entries). ``files`` are the paths the command
    writes, relative to ``out`` (``plots/x.png``; a trailing ``/`` marks a directory). With
    ``overwrite`` the command replaces its own files and leaves every other file alone."""
    path = os.path.abspath(out)
    if os.path.lexists(path) and not os.path.isdir(path):
        raise ValueError(f"{option} {out} is a file, not a directory; choose another {option}")
    if not os.path.isdir(path):
        parent = os.path.dirname(path)
        while not os.path.lexists(parent) and os.path.dirname(parent) != parent:
            parent = os.path.dirname(parent)
        if not os.path.isdir(parent):
            raise ValueError(
                f"{option} {out}: cannot create it, {parent} is a file, not a directory"
            )
        if not os.access(parent, os.W_OK | os.X_OK):
            raise ValueError(f"{option} {out}: cannot create it, {parent} is not writable")
        return
    if not os.access(path, os.W_OK | os.X_OK):
        raise ValueError(f"{option} {out}: the directory is not writable")
    for rel in files:  # a directory where a file goes, or a file where a directory goes
        is_dir = rel.endswith("/")
        parts = rel.rstrip("/").split("/")
        for i in range(1, len(parts) + (1 if is_dir else 0)):
            sub = os.path.join(path, *parts[:i])
            if os.path.lexists(sub) and not os.path.isdir(sub):
                raise ValueError(f"{option} {out}: {sub} is in the way (a file, not a directory)")
        if not is_dir and os.path.isdir(os.path.join(path, *parts)):
            where = os.path.join(out, rel)
            raise ValueError(
                f"{option} {out}: {where} is a directory, not a file: it is in the way"
            )
    entries = sorted(os.listdir(path))
    if not entries or overwrite:
        return
    mine = [r for r in files if os.path.lexists(os.path.join(path, *r.rstrip("/").split("/")))]
    if mine:
        raise ValueError(
            f"{option} {out} already holds {_listing(mine)} (files {writer} writes); pass "
            f"--overwrite to replace them (other files are kept) or choose another {option}"
        )
    raise ValueError(
        f"{option} {out} is not empty (it holds {_listing(entries)}); pass --overwrite to write "
        f"into it (its files are kept) or choose another {option}"
    )


def file_name(name: str, value: Any, *, most: int = 200) -> str:
    """A string that is a file name on every filesystem nh-envs writes to (a scenario or policy
    name becomes one: ``plots/<name>.png``): non-empty, at most ``most`` characters, no control
    or other non-printable character (NUL, newline, tab ...), no space, none of
    ``/ \\ : * ? " < > |``, and neither ``.`` nor ``..``."""
    if not isinstance(value, str):
        raise InvalidTypeError(f"{name} must be a string, got {type(value).__name__} {value!r}")
    bad = sorted(
        {c for c in value if not c.isprintable() or c.isspace() or c in _NOT_IN_FILE_NAMES}
    )
    if not value or value in (".", "..") or len(value) > most or bad:
        why = f" (it holds {', '.join(repr(c) for c in bad)})" if bad else ""
        raise ValueError(
            f"{name} must be a non-empty file name of at most {most} printable characters, "
            f'without spaces or any of / \\ : * ? " < > |{why}, got {value!r}'
        )
    return value
