"""The installed policies, by name: entry points of the group ``nh_envs.policies``.

Every package that brings policies declares an entry point in that group (``baselines`` and
``agents`` are nh-envs's own; a third-party package adds its own, see the README, "Add your own
controller"). The entry point's name is the policies' *group*: a section of ``nh-envs list``
and a value of ``nh-envs bench --policies``. It loads either

* a function returning ``{name: factory}``: a policy factory
  (:mod:`nh_envs.evaluation.policy`) or an object with SB3's ``predict`` per name; or
* a plugin object with ``names()`` (the policy names; an ``ImportError`` means its
  dependencies are missing: the group is listed as unavailable, with that message) and
  ``get(name, **options)`` (a factory), and optionally ``load(path)`` (a factory for a policy
  saved at ``path``, or ``None`` if the path is not one of its own; ``load(path,
  trust_pickle=True)`` when the user allows pickle-based files, which can run code),
  ``train(argv) -> int`` (``nh-envs train``), ``export(src, out, overwrite, env_id)``
  (``nh-envs export``) and ``details = False`` (``nh-envs list`` prints names only, when
  describing a policy is slow).

A name is looked up in the groups in order: ``baselines``, ``agents``, then the others
alphabetically; the first group that has it wins. ``baselines`` and ``agents`` are used even
when the installed metadata does not declare them (a source checkout that was not installed).
"""

from __future__ import annotations

import importlib.metadata as md
import os
import warnings
from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import Any

from ..evaluation.policy import ObjectPolicy, as_factory

__all__ = [
    "ENTRY_POINT_GROUP",
    "Provider",
    "providers",
    "provider",
    "resolve_policy",
    "resolve_policies",
    "group_policies",
    "all_policies",
]

ENTRY_POINT_GROUP = "nh_envs.policies"
#: nh-envs's own groups, in lookup order (pyproject.toml declares the same entry points)
_BUILTIN = (("baselines", "baselines.plugin:plugin"), ("agents", "agents.plugin:plugin"))


class Provider:
    """One entry point of :data:`ENTRY_POINT_GROUP`, loaded on first use (module docstring)."""

    def __init__(self, entry_point: md.EntryPoint) -> None:
        self.group = entry_point.name
        self.entry_point = entry_point
        self._plugin: Any = None
        self._listing: Mapping[str, Any] | None = None

    def __repr__(self) -> str:
        return f"Provider({self.group!r}, {self.entry_point.value!r})"

    def plugin(self) -> Any:
        """The entry point's object (an ``ImportError`` if its package cannot be imported)."""
        if self._plugin is None:
            self._plugin = self.entry_point.load()
        return self._plugin

    def _is_object(self) -> bool:
        obj = self.plugin()
        return callable(getattr(obj, "names", None)) and callable(getattr(obj, "get", None))

    def _mapping(self) -> Mapping[str, Any]:
        if self._listing is None:
            obj = self.plugin()
            if not callable(obj):
                raise TypeError(
                    f"entry point {self.group!r} ({self.entry_point.value}) of "
                    f"{ENTRY_POINT_GROUP!r} must load a function returning {{name: policy}} "
                    f"or an object with names() and get(name); got {obj!r}"
                )
            listing = obj()
            if not isinstance(listing, Mapping):
                raise TypeError(
                    f"entry point {self.group!r} ({self.entry_point.value}) returned "
                    f"{type(listing).__name__}, not a mapping {{name: policy}}"
                )
            self._listing = listing
        return self._listing

    def names(self) -> list[str]:
        """The policy names of the group (``ImportError``: the group is unavailable)."""
        if self._is_object():
            return sorted(self.plugin().names())
        return sorted(self._mapping())

    def status(self) -> tuple[bool, str]:
        """``(available, note)``: whether the group's policies can be listed and run here."""
        try:
            self.names()
        except ImportError as exc:
            return False, str(exc)
        return True, ""

    def get(self, name: str, **options: Any) -> Any:
        """The checked factory of policy ``name`` of this group."""
        if self._is_object():
            return as_factory(self.plugin().get(name, **options))
        if options:
            raise TypeError(
                f"policy {name!r} ({self.group}) takes no options, got {sorted(options)}"
            )
        obj = self._mapping()[name]
        if callable(getattr(obj, "predict", None)):
            return ObjectPolicy(obj, name)
        return as_factory(obj)

    def hook(self, attr: str) -> Callable[..., Any] | None:
        """The plugin's optional ``load`` or ``train`` (``None`` if it has none)."""
        if not self._is_object():
            return None
        fn = getattr(self.plugin(), attr, None)
        return fn if callable(fn) else None

    @property
    def details(self) -> bool:
        """Whether ``nh-envs list`` describes each policy (tasks, observation)."""
        return bool(getattr(self.plugin(), "details", True))


def _entry_points() -> list[md.EntryPoint]:
    found: dict[str, md.EntryPoint] = {}
    for ep in md.entry_points(group=ENTRY_POINT_GROUP):
        if ep.name in found and found[ep.name].value != ep.value:
            warnings.warn(
                f"two {ENTRY_POINT_GROUP!r} entry points are named {ep.name!r} "
                f"({found[ep.name].value} and {ep.value}); using the first",
                RuntimeWarning,
                stacklevel=3,
            )
            continue
        found.setdefault(ep.name, ep)
    for name, value in _BUILTIN:
        found.setdefault(name, md.EntryPoint(name, value, ENTRY_POINT_GROUP))
    order = [name for name, _ in _BUILTIN]
    return sorted(
        found.values(),
        key=lambda ep: (order.index(ep.name) if ep.name in order else len(order), ep.name),
    )


def providers() -> list[Provider]:
    """Every group of installed policies, in lookup order (module docstring)."""
    return [Provider(ep) for ep in _entry_points()]


def find_hook(name: str) -> tuple[Provider | None, Any, list[str]]:
    """The first installed policy package that declares the hook ``name`` (``train``,
    ``sweep``, ``export``): ``(provider, hook, notes)``, or ``(None, None, notes)`` with a note
    per package whose hook could not be imported."""
    notes: list[str] = []
    for p in providers():
        try:
            hook = p.hook(name)
        except ImportError as exc:
            notes.append(f"{p.group}: {exc}")
            continue
        if hook is not None:
            return p, hook, notes
    return None, None, notes


def provider(group: str, among: Sequence[Provider] | None = None) -> Provider | None:
    """The provider of ``group``, or ``None``."""
    for p in providers() if among is None else among:
        if p.group == group:
            return p
    return None


def _load_path(path: str, provs: Sequence[Provider], trust_pickle: bool = False) -> Any:
    notes = []
    for p in provs:
        try:
            load = p.hook("load")
        except ImportError as exc:
            notes.append(f"{p.group}: {exc}")
            continue
        if load is None:
            continue
        ok, note = p.status()
        if not ok:
            notes.append(f"{p.group}: {note}")
            continue
        factory = load(path, trust_pickle=True) if trust_pickle else load(path)
        if factory is not None:
            return as_factory(factory)
    if notes:
        raise ImportError(f"cannot load the policy at {path!r}: {'; '.join(notes)}")
    raise ValueError(f"{path!r}: no installed policy package loads this path")


def _resolve(
    policy: Any, provs: Sequence[Provider], options: Mapping[str, Any], trust_pickle: bool = False
) -> Any:
    if not isinstance(policy, (str, os.PathLike)):
        if options:
            raise TypeError("options apply to policy names only")
        return as_factory(policy)
    name = os.fspath(policy)
    known: list[str] = []
    unavailable: list[str] = []
    for p in provs:
        ok, note = p.status()
        if not ok:
            unavailable.append(f" ({p.group} are not available: {note})")
            continue
        names = p.names()
        if name in names:
            return p.get(name, **options)
        known += names
    if os.path.exists(name):
        if options:
            raise TypeError(f"options {sorted(options)} apply to policy names, not {name!r}")
        return _load_path(name, provs, trust_pickle)
    groups = ", ".join(p.group for p in provs)
    raise ValueError(
        f"unknown policy {name!r}: not an installed policy ({groups}) or an existing path; "
        f"choose one of {known}{''.join(unavailable)}"
    )


def resolve_policy(policy: Any, *, trust_pickle: bool = False, **options: Any) -> Any:
    """A checked policy factory from a name, a path, a factory or a ``predict`` object.

    ``options`` go to the group's ``get`` (a baseline's gains); ``trust_pickle`` lets a path
    be a pickle-based file (unpickling runs any code it holds: files you trust only).
    """
    return _resolve(policy, providers(), options, trust_pickle)


def resolve_policies(policies: Iterable[Any]) -> list[Any]:
    """:func:`resolve_policy` of each (one look-up of the entry points)."""
    provs = providers()
    return [_resolve(p, provs, {}) for p in policies]


def group_policies(group: str) -> list[Any]:
    """The factories of every policy of ``group`` (``ValueError`` for an unknown group,
    ``ImportError`` naming what to install for an unavailable one)."""
    provs = providers()
    p = provider(group, provs)
    if p is None:
        raise ValueError(
            f"unknown policy group {group!r}; choose one of {[q.group for q in provs]}"
        )
    return [p.get(n) for n in p.names()]


def all_policies() -> tuple[list[Any], list[str]]:
    """Every policy of every available group, and a note per unavailable group."""
    specs: list[Any] = []
    notes: list[str] = []
    for p in providers():
        ok, why = p.status()
        if ok:
            specs += [p.get(n) for n in p.names()]
        else:
            notes.append(f"{p.group} skipped: {why}")
    return specs, notes
