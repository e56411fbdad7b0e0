"""The old flat module paths of :mod:`agents`, kept for one release.

The modules moved into three subpackages: :mod:`agents.training` (configs, algorithms, envs,
callbacks, the CLI, sweeps, the trainer, the evaluation), :mod:`agents.files` (the agent
directory: card, schemas, safe format, legacy format, export, load) and :mod:`agents.wrappers`
(residual, features, the vector adapter). ``import agents`` puts :class:`MovedModuleFinder` on
:data:`sys.meta_path`: importing an old path (``agents.card``, ``agents.load`` ...) warns with a
:class:`DeprecationWarning` and gives the module at its new path, the same object, so
``agents.card.write_card is agents.files.card.write_card`` and a monkeypatch through either
path is seen by both. ``agents.training`` was the trainer module and is now its subpackage,
which still exports ``train``.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.machinery
import sys
import warnings
from types import ModuleType

__all__ = ["MOVED", "MovedModuleFinder", "install"]

#: old module path -> new module path
MOVED: dict[str, str] = {
    **{
        f"agents.{m}": f"agents.training.{m}"
        for m in (
            "algorithms",
            "callbacks",
            "cli",
            "config",
            "envs",
            "evaluation",
            "sweep",
            "sweep_config",
        )
    },
    **{
        f"agents.{m}": f"agents.files.{m}"
        for m in ("card", "card_schema", "export", "legacy", "load", "policy_schema", "safe_format")
    },
    **{f"agents.{m}": f"agents.wrappers.{m}" for m in ("features", "residual", "vec_env")},
}


class MovedModuleFinder(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """Finds the old paths of :data:`MOVED` and loads each as its new module, with a warning."""

    def __init__(self) -> None:
        self._specs: dict[str, importlib.machinery.ModuleSpec | None] = {}

    def find_spec(
        self, fullname: str, path: object = None, target: ModuleType | None = None
    ) -> importlib.machinery.ModuleSpec | None:
        if fullname not in MOVED:
            return None
        return importlib.machinery.ModuleSpec(fullname, self)

    def create_module(self, spec: importlib.machinery.ModuleSpec) -> ModuleType:
        new = MOVED[spec.name]
        warnings.warn(
            f"{spec.name} moved to {new}; the old path goes in the next release",
            DeprecationWarning,
            stacklevel=2,  # warnings skips the import system's frames: the import statement
        )
        module = importlib.import_module(new)
        self._specs[spec.name] = module.__spec__  # the import system stamps the alias spec on it
        return module

    def exec_module(self, module: ModuleType) -> None:
        """Nothing to run (the module ran at its new path); give it back its own spec."""
        alias = module.__spec__
        if alias is not None:
            module.__spec__ = self._specs.pop(alias.name, alias)


class _Package(ModuleType):
    """The ``agents`` package's module type: importing an old path binds the moved module as an
    attribute of ``agents`` (``import agents.card`` then ``agents.card.write_card``), except
    where ``agents`` has a public name of its own there: ``import agents.load`` leaves the
    function ``agents.load`` in place (the module is ``sys.modules["agents.load"]``)."""

    def __setattr__(self, name: str, value: object) -> None:
        old = f"{self.__name__}.{name}"
        if (
            old in MOVED
            and isinstance(value, ModuleType)
            and value.__name__ == MOVED[old]
            and not isinstance(self.__dict__.get(name, value), ModuleType)
        ):
            return
        super().__setattr__(name, value)


def install(package: ModuleType) -> None:
    """Put :class:`MovedModuleFinder` first on :data:`sys.meta_path`, once (it answers for the
    names of :data:`MOVED` only, before a path finder could find a stale file of an old
    install, or an editable install's source tree, at the old path), and make ``package``
    (``agents``) keep its public names (:class:`_Package`)."""
    if not any(isinstance(f, MovedModuleFinder) for f in sys.meta_path):
        sys.meta_path.insert(0, MovedModuleFinder())
    package.__class__ = _Package
