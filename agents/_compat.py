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

from types import ModuleType

from nh_envs.compat import MovedModuleFinder
from nh_envs.compat import install as _install_finder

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
    """Put the core's :class:`~nh_envs.compat.MovedModuleFinder` of :data:`MOVED` first on
    :data:`sys.meta_path`, once (it answers for the names of :data:`MOVED` only, before a path
    finder could find a stale file of an old install, or an editable install's source tree, at
    the old path), and make ``package`` (``agents``) keep its public names (:class:`_Package`)."""
    _install_finder(MOVED)
    package.__class__ = _Package
