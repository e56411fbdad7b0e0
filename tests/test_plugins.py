"""Policies found through the entry points of ``nh_envs.policies``: nh-envs's own groups, and a
third-party package (a distribution made in the test: a ``*.dist-info`` with
``entry_points.txt`` on sys.path) that appears in ``nh-envs list`` and runs in ``eval`` and
``bench`` with no change to nh-envs."""

from __future__ import annotations

import csv
import importlib
import json
import sys
import textwrap

import pytest

from nh_envs.bench import policies
from nh_envs.bench.cli import main

TRACK = "nh_envs/Tracking-v0"

_MODULE = '''
"""A third-party controller package for nh-envs."""
import numpy as np


class Creep:
    """A plain predict object: a small constant forward torque."""

    observation_mode = "measurement"
    tasks = ("tracking",)

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        obs = np.asarray(observation)
        return np.tile(np.float32([0.2, 0.2]), (obs.shape[0], 1)), state


class CreepFactory:
    """A policy factory: builds a fresh Creep for every episode."""

    name = "creep_factory"
    observation_mode = "measurement"
    tasks = ("tracking",)

    def build(self, env):
        return Creep()


def policies():
    return {"creep": Creep(), "creep_factory": CreepFactory()}
'''


@pytest.fixture
def third_party(tmp_path, monkeypatch):
    """Install the package ``nhe_thirdparty`` (entry point group ``thirdparty``) for the test."""
    (tmp_path / "nhe_thirdparty.py").write_text(_MODULE)
    info = tmp_path / "nhe_thirdparty-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: nhe-thirdparty\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text(
        textwrap.dedent(
            """\
            [nh_envs.policies]
            thirdparty = nhe_thirdparty:policies
            """
        )
    )
    monkeypatch.syspath_prepend(str(tmp_path))  # worker processes inherit sys.path
    importlib.invalidate_caches()
    yield tmp_path
    sys.modules.pop("nhe_thirdparty", None)


def _run(capsys, *argv):
    rc = main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err


def test_own_groups_come_first_and_resolve():
    groups = [p.group for p in policies.providers()]
    assert groups[:2] == ["baselines", "agents"]
    f = policies.resolve_policy("backstepping")
    assert (f.name, f.kind, f.observation_mode, f.tasks) == (
        "backstepping",
        "baseline",
        "measurement",
        ("tracking",),
    )
    with pytest.raises(ValueError, match="unknown policy 'nope'.*backstepping"):
        policies.resolve_policy("nope")


def test_own_groups_without_installed_metadata(monkeypatch):
    """A source checkout that was not pip-installed still finds baselines and agents."""
    monkeypatch.setattr(policies.md, "entry_points", lambda group: [])
    assert [p.group for p in policies.providers()] == ["baselines", "agents"]
    assert "backstepping" in policies.provider("baselines").names()


def test_a_third_party_package_is_listed(third_party, capsys):
    assert "thirdparty" in [p.group for p in policies.providers()]
    rc, out, _ = _run(capsys, "list")
    assert rc == 0
    section = out.split("thirdparty:\n")[1].split("suites:")[0]
    assert "creep " in section and "tasks=tracking  observation=measurement" in section
    assert "creep_factory" in section
    rc, out, _ = _run(capsys, "list", "--json")
    doc = json.loads(out)
    assert {e["name"] for e in doc["thirdparty"]} == {"creep", "creep_factory"}
    assert doc["thirdparty_note"] == ""


def test_a_third_party_policy_runs_in_eval(third_party, capsys):
    kw = json.dumps({"duration": 1.0})
    rc, out, err = _run(
        capsys, "eval", "--policy", "creep", "--env", TRACK, "--env-kwargs", kw, "--episodes", "2"
    )
    assert rc == 0, err
    assert out.startswith("creep on nh_envs/Tracking-v0") and "95% hi" in out
    # a factory, in worker processes (the factory and its package pickle by reference)
    rc, out, err = _run(
        capsys,
        "eval",
        "--policy",
        "creep_factory",
        "--env",
        TRACK,
        "--env-kwargs",
        kw,
        "--episodes",
        "2",
        "--n-jobs",
        "2",
        "--json",
    )
    assert rc == 0, err
    doc = json.loads(out)
    assert doc["policy"] == "creep_factory"
    assert [e["status"] for e in doc["episodes"]] == ["ok", "ok"]
    rc, out, _ = _run(
        capsys, "eval", "--policy", "creep", "--env", "nh_envs/Parking-v0", "--episodes", "1"
    )
    assert rc == 0 and "not applicable" in out


def test_a_third_party_group_runs_in_bench(third_party, tmp_path, capsys):
    suite = tmp_path / "suite.json"
    suite.write_text(
        json.dumps(
            [
                {
                    "name": "short",
                    "env_id": TRACK,
                    "env_kwargs": {"duration": 1.0},
                    "seeds": [1000],
                },
                {"name": "park", "env_id": "nh_envs/Parking-v0", "env_kwargs": {"duration": 1.0}},
            ]
        )
    )
    out = tmp_path / "results"
    argv = ["bench", "--suite", str(suite), "--out", str(out), "--n-jobs", "1", "--no-plots"]
    rc, _, err = _run(capsys, *argv, "--policies", "thirdparty")
    assert rc == 0, err
    with open(out / "leaderboard.csv", newline="") as fh:
        rows = {(r["scenario"], r["policy"]): r for r in csv.DictReader(fh)}
    assert rows[("short", "creep")]["status"] == "ok"
    assert rows[("short", "creep_factory")]["status"] == "ok"
    assert rows[("park", "creep")]["status"] == "n/a"
    run = json.loads((out / "run.json").read_text())
    kinds = {p["name"]: (p["kind"], p["source"]) for p in run["policies"]}
    assert kinds == {
        "creep": ("object", "Creep"),
        "creep_factory": ("CreepFactory", "CreepFactory"),
    }
    # mixed with a baseline by name
    # --overwrite: the first run's results are there
    argv += ["--overwrite", "--scenarios", "short"]
    rc, _, err = _run(capsys, *argv, "--policies", "creep,backstepping")
    assert rc == 0, err


def test_an_unavailable_group_is_listed_with_its_reason(tmp_path, monkeypatch, capsys):
    info = tmp_path / "nhe_broken-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: nhe-broken\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text("[nh_envs.policies]\nbroken = nhe_missing:policies\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    rc, out, _ = _run(capsys, "list")
    assert rc == 0
    assert "broken:\n  (none: No module named 'nhe_missing')" in out
    rc, _, err = _run(capsys, "bench", "--suite", "smoke", "--policies", "broken")
    assert rc == 2 and "--policies broken: No module named 'nhe_missing'" in err
