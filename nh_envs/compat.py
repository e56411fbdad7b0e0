"""The old import paths of the modules that moved, kept for one release.

The simulator's internals moved into :mod:`nh_envs.sim` and the tabulated reference into
:mod:`nh_envs.references.table`. ``import nh_envs`` installs :class:`MovedModuleFinder` on
:data:`sys.meta_path`: importing an old path (``nh_envs.config``, ``nh_envs.step`` ...) warns
once with a :class:`DeprecationWarning` and gives the module at its new path, the same object,
so ``nh_envs.config.EnvConfig is nh_envs.sim.config.EnvConfig``. ``nh_envs.estimation`` (the EKF)
moved to ``baselines.estimation`` and has no alias here: the core never imports ``baselines``.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.machinery
import sys
import warnings
from collections.abc import Mapping
from types import ModuleType

#: old module path -> new module path
MOVED: dict[str, str] = {
    "nh_envs.config": "nh_envs.sim.config",
    "nh_envs.episode": "nh_envs.sim.episode",
    "nh_envs.measurement": "nh_envs.sim.measurement",
    "nh_envs.randomization": "nh_envs.sim.randomization",
    "nh_envs.step": "nh_envs.sim.step",
    "nh_envs.tasks": "nh_envs.sim.tasks",
    "nh_envs.reference_table": "nh_envs.references.table",
}


def _warn(old: str, stacklevel: int, moved: Mapping[str, str] = MOVED) -> str:
    """Warn that ``old`` moved; return its new path."""
    new = moved[old]
    warnings.warn(
        f"{old} moved to {new}; the old path goes in the next release",
        DeprecationWarning,
        stacklevel=stacklevel + 1,
    )
    return new


class MovedModuleFinder(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """Finds the old paths of a table ``moved`` (old path -> new path; :data:`MOVED` by
    default) and loads each as its new module, with a warning. The agents package uses it
    with its own table."""

    def __init__(self, moved: Mapping[str, str] = MOVED) -> None:
        self.moved = moved
        self._specs: dict[str, importlib.machinery.ModuleSpec | None] = {}

    def find_spec(
        self, fullname: str, path: object = None, target: ModuleType | None = None
    ) -> importlib.machinery.ModuleSpec | None:
        if fullname not in self.moved:
            return None
        return importlib.machinery.ModuleSpec(fullname, self)

    def create_module(self, spec: importlib.machinery.ModuleSpec) -> ModuleType:
        # stacklevel 2: the warnings module skips the import system's frames, so the warning
        # names the user's import statement
        module = importlib.import_module(_warn(spec.name, stacklevel=2, moved=self.moved))
        # the import system stamps the alias spec on the module it gets; keep the real one
        self._specs[spec.name] = module.__spec__
        return module

    def exec_module(self, module: ModuleType) -> None:
        """Nothing to run (the module ran at its new path); give it back its own spec."""
        alias = module.__spec__
        if alias is not None:
            module.__spec__ = self._specs.pop(alias.name, alias)


def install(moved: Mapping[str, str] = MOVED) -> None:
    """Put a :class:`MovedModuleFinder` of ``moved`` first on :data:`sys.meta_path`, once per
    table (before any finder of stale files at the old paths)."""
    if not any(isinstance(f, MovedModuleFinder) and f.moved is moved for f in sys.meta_path):
        sys.meta_path.insert(0, MovedModuleFinder(moved))


def moved_attribute(name: str) -> ModuleType:
    """``nh_envs.<old name>`` as an attribute (the module ``__getattr__`` of :mod:`nh_envs`)."""
    old = f"nh_envs.{name}"
    if old not in MOVED:
        raise AttributeError(f"module 'nh_envs' has no attribute {name!r}")
    return importlib.import_module(_warn(old, stacklevel=3))  # the attribute access's line
