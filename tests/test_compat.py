"""The old import paths of the moved modules (nh_envs.compat): a DeprecationWarning, same object."""

from __future__ import annotations

import importlib
import sys

import pytest

import nh_envs
from nh_envs.compat import MOVED


@pytest.mark.parametrize("old", sorted(MOVED))
def test_old_path_warns_and_is_the_new_module(old: str) -> None:
    new = importlib.import_module(MOVED[old])
    sys.modules.pop(old, None)
    with pytest.warns(DeprecationWarning, match=f"{old} moved to {MOVED[old]}"):
        module = importlib.import_module(old)
    assert module is new
    assert module.__spec__ is not None and module.__spec__.name == MOVED[old]
    assert sys.modules[old] is new


def test_old_names_are_the_same_objects() -> None:
    from nh_envs.sim.config import EnvConfig
    from nh_envs.sim.tasks import wrap_angle

    for old in ("nh_envs.config", "nh_envs.tasks"):
        sys.modules.pop(old, None)
    with pytest.warns(DeprecationWarning):
        from nh_envs.config import EnvConfig as OldEnvConfig
    with pytest.warns(DeprecationWarning):
        from nh_envs.tasks import wrap_angle as old_wrap_angle
    assert OldEnvConfig is EnvConfig and old_wrap_angle is wrap_angle


def test_old_path_as_attribute_warns() -> None:
    from nh_envs.sim import step

    if "step" in vars(nh_envs):  # set by an earlier `import nh_envs.step`
        delattr(nh_envs, "step")
    with pytest.warns(DeprecationWarning, match="nh_envs.step moved"):
        assert nh_envs.step is step
    with pytest.raises(AttributeError, match="no attribute 'nonexistent'"):
        _ = nh_envs.nonexistent  # type: ignore[attr-defined]


def test_removed_modules_stay_removed() -> None:
    """``nh_envs.metrics`` (a shim) and ``nh_envs.estimation`` (now ``baselines.estimation``:
    the core never imports baselines) have no file and no alias."""
    from pathlib import Path

    root = Path(nh_envs.__file__).parent
    for gone in ("metrics", "estimation"):
        assert not (root / f"{gone}.py").exists()
        assert f"nh_envs.{gone}" not in MOVED
    assert len([p for p in root.glob("*.py")]) <= 10  # the root shows the public faces only


def test_the_repo_uses_the_new_paths() -> None:
    """Importing the envs, baselines and the bench layer triggers no old path."""
    import subprocess

    code = (
        "import warnings; warnings.filterwarnings('error', '.* moved to ', DeprecationWarning)\n"
        "import nh_envs, nh_envs.env, nh_envs.vector, nh_envs.evaluation, baselines\n"
        "import nh_envs.bench.cli\n"
        "import gymnasium as gym; gym.make('nh_envs/Tracking-v0').reset(seed=0)\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)
