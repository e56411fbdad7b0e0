"""Every training seed of a shipped agent: ``benchmarks/agent_seeds.py ship`` writes each run as
``seeds/<k>/`` and the median at the top, ``agents.load(name, seed=k)`` loads each, and the
bench runs every seed under the agent's name (nh_envs.bench.seeds)."""

from __future__ import annotations

import importlib.util
import json
import shutil
from dataclasses import dataclass
from pathlib import Path

import pytest

pytest.importorskip("torch")
pytest.importorskip("stable_baselines3")

import sys  # noqa: E402

import agents  # noqa: E402
from agents.plugin import plugin as _plugin  # noqa: E402
from nh_envs.bench import seeds as bench_seeds  # noqa: E402
from nh_envs.bench.leaderboard import run_bench  # noqa: E402
from nh_envs.bench.results_store import ResultsStore, read  # noqa: E402
from nh_envs.bench.suites import get_suite  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
# the modules that define them (wherever the agents package keeps them)
agent_load = sys.modules[agents.load.__module__]
agent_plugin = sys.modules[type(_plugin).__module__]


def _agent_seeds_module():
    spec = importlib.util.spec_from_file_location(
        "agent_seeds", ROOT / "benchmarks" / "agent_seeds.py"
    )
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _fake_runs(tmp_path: Path, scales: list[float]) -> list[Path]:
    """Copies of the shipped ppo_tracking as runs of seeds 0..n-1 whose headline is scaled."""
    src = agents.shipped()["ppo_tracking"]
    runs = []
    for k, scale in enumerate(scales):
        r = tmp_path / "runs" / f"s{k}"
        shutil.copytree(src, r, ignore=shutil.ignore_patterns("seeds"))
        card = json.loads((r / "card.json").read_text())
        card["seed"] = k
        card["final_eval"] = {
            sc: {**row, "rmse_pos_ss": row["rmse_pos_ss"] * scale}
            for sc, row in card["final_eval"].items()
        }
        (r / "card.json").write_text(json.dumps(card))
        runs.append(r)
    return runs


def test_ship_every_seed_and_the_median_at_the_top(tmp_path, monkeypatch):
    mod = _agent_seeds_module()
    runs = _fake_runs(tmp_path, [3.0, 1.0, 2.0, 5.0, 4.0])  # median headline: seed 0
    root = tmp_path / "pretrained"
    dest = mod.ship("ppo_tracking", runs, dest_root=root)
    monkeypatch.setattr(agent_load, "PRETRAINED_DIR", root)
    monkeypatch.setattr(agent_plugin, "_CACHE", {})
    top = json.loads((dest / "card.json").read_text())
    assert top["shipped_seed"] == 0 and top["tuned_on_split"] == "dev"
    assert sorted(agents.seeds("ppo_tracking")) == [0, 1, 2, 3, 4]
    for k in range(5):
        pol = agents.load("ppo_tracking", seed=k)
        assert pol.card["seed"] == k and pol.card["tuned_on_split"] == "dev"
        assert pol.name == "ppo_tracking"
    median = dest / "seeds" / "0" / "model.safetensors"
    assert (dest / "model.safetensors").read_bytes() == median.read_bytes()
    with pytest.raises(agents.AgentLoadError, match="no training seed 7"):
        agents.load("ppo_tracking", seed=7)
    # the bench expands the agent into its seeds, the shipped (median) one first
    fac = agent_plugin.plugin.get("ppo_tracking")
    subs = bench_seeds.expand([fac])
    assert [s.name for s in subs] == [f"ppo_tracking@{k}" for k in (0, 1, 2, 3, 4)]
    assert {bench_seeds.policy_name(s) for s in subs} == {"ppo_tracking"}
    assert [s.training_seed for s in subs] == [0, 1, 2, 3, 4]


def test_every_shipped_seed_loads_and_the_median_is_shipped():
    for name, path in agents.shipped().items():
        have = agents.seeds(name)
        top = agents.load(name)
        if not have:
            continue
        assert len(have) >= 5, f"{name}: ships {len(have)} training seeds, the protocol says 5"
        median = top.card["shipped_seed"]
        assert median in have
        assert (path / "model.safetensors").read_bytes() == (
            have[median] / "model.safetensors"
        ).read_bytes()
        for k in have:
            assert agents.load(name, seed=k).card["seed"] == k


class _Zero:
    observation_mode = "task"
    tasks = None

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        import numpy as np

        return np.zeros((1, 2), dtype=np.float32), state


@dataclass(frozen=True)
class _Seed:
    name: str
    policy_name: str
    training_seed: int
    observation_mode: str = "task"
    tasks: tuple[str, ...] | None = None

    def build(self, env):
        return _Zero()


@dataclass(frozen=True)
class _Seeded:
    name: str = "fake"
    observation_mode: str = "task"
    tasks: tuple[str, ...] | None = None

    def seed_factories(self):
        return [_Seed(f"fake@{k}", "fake", k) for k in (3, 1)]

    def build(self, env):
        return _Zero()


def test_the_bench_runs_every_training_seed_under_the_policy_name(tmp_path):
    scs = [s for s in get_suite("smoke") if s.name == "smoke_circle"]
    with ResultsStore.in_dir(str(tmp_path)) as store:
        res = run_bench("smoke", scs, [_Seeded()], store=store, rerun_series=False)
    (entry,) = res.entries
    assert entry.policy == "fake" and entry.episodes == 4
    assert entry.training_seeds == (1, 1, 3, 3)
    assert "smoke_circle" in res.reference  # the zero-torque reference ran
    recs = [r for r in read(tmp_path / "episodes.jsonl") if r["policy"] == "fake"]
    assert sorted((r["training_seed"], r["seed"]) for r in recs) == [
        (1, 1000),
        (1, 1001),
        (3, 1000),
        (3, 1001),
    ]
