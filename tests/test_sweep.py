"""``nh-envs sweep``: sweep files and their variants, the training's evaluation hook, and the
smoke sweep (2 learning rates x 2 seeds, 2048 steps, ASHA) on a local Ray cluster of 2 CPUs,
interrupted with Ctrl-C and resumed (Tune's experiment restore), its best agent loaded."""

from __future__ import annotations

import csv
import json
import logging
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

pytest.importorskip("stable_baselines3")
pytest.importorskip("torch")

from agents.training.config import TrainArgs  # noqa: E402
from agents.training.sweep_config import expand, load_sweep  # noqa: E402
from nh_envs.bench.cli import main  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
SMOKE = "ppo_tracking_smoke"


def test_variants_are_the_grid_times_seeded_draws():
    search = {
        "hyperparams.learning_rate": {"grid": [1e-4, 3e-4]},
        "hyperparams.ent_coef": {"loguniform": [1e-5, 1e-2]},
        "n_envs": {"randint": [2, 4]},
        "hyperparams.policy_kwargs.net_arch": {"choice": [[16], [32, 32]]},
    }
    a = expand(search, samples=3, sample_seed=7)
    assert a == expand(search, samples=3, sample_seed=7)  # the same variants on every run
    assert len(a) == 6 and [v["hyperparams.learning_rate"] for v in a] == [1e-4] * 3 + [3e-4] * 3
    assert all(1e-5 <= v["hyperparams.ent_coef"] <= 1e-2 and 2 <= v["n_envs"] <= 4 for v in a)
    assert expand(search, samples=3, sample_seed=8) != a
    assert len(expand({"a": {"grid": [1, 2]}, "b": {"grid": [3, 4, 5]}}, samples=5)) == 6
    with pytest.raises(TypeError, match=r"search\.x got unknown key\(s\) \['gird'\]"):
        expand({"x": {"gird": [1]}})


def test_sweep_files_resolve_and_errors_name_the_key(tmp_path):
    sw = load_sweep(SMOKE)
    assert len(sw.variants) == 2 and sw.seeds == (0, 1) and sw.asha is not None
    cfg = sw.trial_config(1)
    assert cfg["hyperparams"]["learning_rate"] == 1e-3 and cfg["timesteps"] == 2048
    assert cfg["hyperparams"]["gamma"] == 0.99  # the base config's value, kept
    args = sw.train_args(1, 0, tmp_path / "config.yaml", tmp_path / "agent")
    assert isinstance(args, TrainArgs) and args.checkpoint_freq == 0 and args.seed == 0
    assert load_sweep("ppo_tracking_lr").variants  # the shipped real sweep is valid

    def bad(**changes):
        data = {**yaml.safe_load((ROOT / "agents/configs/sweeps" / f"{SMOKE}.yaml").read_text())}
        data.update(changes)
        p = tmp_path / "bad.yaml"
        p.write_text(yaml.safe_dump(data))
        return p

    with pytest.raises(TypeError, match="unknown key.*'sedes'"):
        load_sweep(bad(sedes=[0]))
    with pytest.raises(ValueError, match="metric must be <scenario>/<metric>"):
        load_sweep(bad(metric="heldout/nope"))
    with pytest.raises(TypeError, match=r"variant v0.*unknown key.*'n_env'"):
        load_sweep(bad(search={"n_env": {"grid": [1]}}))
    with pytest.raises(FileNotFoundError, match="shipped sweeps"):
        load_sweep("nope")


def test_train_reports_each_periodic_evaluation(tmp_path):
    """The hook ``train(args, on_eval=...)``: called after each periodic evaluation with what
    the card's evaluation history records."""
    from agents.training.trainer import train

    cfg = {
        "algo": "ppo",
        "timesteps": 256,
        "n_envs": 2,
        "hyperparams": {"n_steps": 64, "batch_size": 64, "n_epochs": 1},
        "eval": {"freq": 128, "episodes": 1, "scenarios": {"heldout": {}}},
        "checkpoint_freq": 0,
    }
    path = tmp_path / "c.yaml"
    path.write_text(yaml.safe_dump(cfg))
    seen = []
    out = train(
        TrainArgs(
            algo="ppo",
            env_kwargs={"reference": "circle", "duration": 1.0},
            config=str(path),
            out=str(tmp_path / "a"),
            progress_bar=False,
        ),
        on_eval=lambda t, m: seen.append((t, m)),
    )
    card = json.loads((out / "card.json").read_text())
    assert [t for t, _ in seen] == [128, 256]
    assert [h["timesteps"] for h in card["eval_history"][:2]] == [128, 256]
    assert (
        seen[0][1]["heldout"]["rmse_pos_ss"]
        == card["eval_history"][0]["metrics"]["heldout"]["rmse_pos_ss"]
    )


# -- on a local Ray cluster ------------------------------------------------------------------
@pytest.fixture(scope="module")
def cluster():
    ray = pytest.importorskip("ray")
    pytest.importorskip("ray.tune")
    ray.init(num_cpus=2, include_dashboard=False, logging_level=logging.WARNING)
    try:
        yield ray.get_runtime_context().gcs_address
    finally:
        ray.shutdown()


def _cards(out: Path) -> dict[str, str]:
    """trial -> its finished agent's card ``created`` stamp."""
    return {
        p.parents[1].name: json.loads(p.read_text())["created"]
        for p in out.glob("tune/*/checkpoint_*/card.json")
    }


def _finished(out: Path) -> set[str]:
    """The trials whose final report Tune recorded (in result.json, written by the driver; a
    checkpoint the driver had not recorded when interrupted is trained again)."""
    done = set()
    for p in out.glob("tune/*/result.json"):
        for line in p.read_text().splitlines():
            try:
                if json.loads(line).get("final"):
                    done.add(p.parent.name)
            except json.JSONDecodeError:  # a line being written
                pass
    return done


@pytest.mark.xdist_group("ray")
def test_smoke_sweep_interrupted_resumed_and_its_best_agent_loads(cluster, tmp_path, capsys):
    out = tmp_path / "sweep"
    proc = subprocess.Popen(
        [sys.executable, "-m", "nh_envs.bench.cli", "sweep", SMOKE, "--out", str(out)]
        + ["--address", cluster],
        cwd=ROOT,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.monotonic() + 600  # the first trial, on a busy machine
    while time.monotonic() < deadline and proc.poll() is None and not _finished(out):
        time.sleep(0.1)
    proc.send_signal(signal.SIGINT)  # Ctrl-C after the first trial finished
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err[-3000:]
    assert "rerun with --resume" in err
    recorded = _finished(out)
    before = {t: stamp for t, stamp in _cards(out).items() if t in recorded}
    assert 1 <= len(before) == len(recorded) < 4
    assert main(["sweep", SMOKE, "--out", str(out)]) == 2  # not over it without --resume
    assert "pass --resume" in capsys.readouterr().err
    assert main(["sweep", SMOKE, "--out", str(out), "--resume"]) == 0  # in this Ray session
    after = _cards(out)
    assert all(after[t] == stamp for t, stamp in before.items())  # finished trials kept
    with open(out / "results.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert sorted(r["trial"] for r in rows) == ["v0_s0", "v0_s1", "v1_s0", "v1_s1"]
    assert {r["status"] for r in rows} <= {"finished", "stopped"}  # ASHA may stop some
    values = [float(r["heldout/rmse_pos_ss"]) for r in rows]
    assert values == sorted(values)  # best first
    best_row = next(r for r in rows if r["status"] == "finished")
    md = (out / "results.md").read_text()
    assert "## Variants" in md and "Best trial" in md
    import agents
    from nh_envs.bench import evaluate

    best = agents.load(out / "best")
    card = json.loads((out / "best" / "card.json").read_text())
    assert card["name"] == f"{SMOKE}_{best_row['trial']}" and card["timesteps"] == 2048
    res = evaluate(best, "nh_envs/Tracking-v0", {"reference": "circle", "duration": 1.0}, 1)
    assert res.applicable


def test_sweep_without_ray_names_the_install(monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "ray", None)  # `import ray` raises ImportError
    assert main(["sweep", SMOKE, "--out", "unused"]) == 1  # a missing optional package
    assert "nh-envs sweep needs Ray; install it with: pip install 'nh-envs[ray]'" in (
        capsys.readouterr().err
    )
    assert main(["sweep", "--help"]) == 0
    assert "usage: nh-envs sweep" in capsys.readouterr().out
