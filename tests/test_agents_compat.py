"""The layout of the agents package, and its old flat module paths (agents._compat)."""

from __future__ import annotations

import importlib
import os
import pkgutil
import subprocess
import sys
import warnings
from pathlib import Path

import pytest

import agents
from agents._compat import MOVED


def test_agents_top_holds_at_most_eight_modules():
    top = [m.name for m in pkgutil.iter_modules(agents.__path__) if not m.ispkg]
    assert sorted(top) == ["_compat", "plugin"]  # with __init__: 3 modules at the top
    subs = sorted(m.name for m in pkgutil.iter_modules(agents.__path__) if m.ispkg)
    assert subs == ["files", "training", "wrappers"]


def test_public_api_unchanged():
    public = "load shipped train TrainArgs ResidualWrapper NativeVecEnv AgentPolicy AgentLoadError"
    # the API before the split, plus seeds() (a shipped agent's training seeds, the protocol's)
    assert sorted(agents.__all__) == sorted([*public.split(), "seeds"])
    assert callable(agents.load) and callable(agents.shipped) and callable(agents.train)
    assert agents.ResidualWrapper.__module__ == "agents.wrappers.residual"
    assert agents.TrainArgs.__module__ == "agents.training.config"
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        agents.nope  # noqa: B018


@pytest.mark.parametrize("old", sorted(MOVED))
def test_old_path_warns_and_is_the_moved_module(old):
    new = importlib.import_module(MOVED[old])
    sys.modules.pop(old, None)
    with pytest.warns(DeprecationWarning, match=f"{old} moved to {MOVED[old]}"):
        mod = importlib.import_module(old)
    assert mod is new
    assert mod.__name__ == MOVED[old] and mod.__spec__.name == MOVED[old]
    assert sys.modules[old] is new
    assert callable(agents.load)  # `import agents.load` leaves the function agents.load


def test_old_from_import_and_monkeypatch_through_the_old_path(monkeypatch):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        import agents.config as old_config
        from agents.load import AgentLoadError, load
    from agents.training import config as new_config

    assert load is agents.load and AgentLoadError is agents.AgentLoadError
    monkeypatch.setattr(old_config, "EVAL_SEED", -1)
    assert new_config.EVAL_SEED == -1


def test_importing_agents_stays_light_and_new_paths_do_not_warn():
    code = (
        "import sys, warnings; warnings.simplefilter('error', DeprecationWarning)\n"
        "import agents, agents.training.config, agents.files.card_schema, agents.wrappers.residual\n"
        "heavy = [m for m in ('torch', 'stable_baselines3', 'agents.training.trainer') if m in sys.modules]\n"
        "assert not heavy, heavy\n"
    )
    root = str(Path(agents.__file__).resolve().parents[1])  # this checkout, not an install
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([root, os.environ.get("PYTHONPATH", "")])}
    subprocess.run([sys.executable, "-c", code], check=True, env=env)


def test_the_warning_points_at_the_import_statement():
    sys.modules.pop("agents.sweep_config", None)
    with pytest.warns(DeprecationWarning, match="agents.sweep_config moved") as record:
        import agents.sweep_config  # noqa: F401
    assert record[0].filename == __file__
