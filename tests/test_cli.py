"""The nh-envs CLI: list, eval (table and JSON), bench on the smoke suite end to end, play to a
GIF and an MP4, the train delegation, --out and --overwrite, and the error messages on bad input
(the table of bad invocations is tests/test_cli_errors.py)."""

from __future__ import annotations

import csv
import json
import sys

import pytest

from nh_envs.bench.cli import main
from nh_envs.bench.suites import get_suite

TRACK = "nh_envs/Tracking-v0"


def _run(capsys, *argv):
    rc = main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err


def test_list(capsys):
    rc, out, _ = _run(capsys, "list")
    assert rc == 0
    for word in (TRACK, "nh_envs/Parking-v0", "backstepping", "default", "smoke", "agents:"):
        assert word in out
    rc, out, _ = _run(capsys, "list", "--json")
    doc = json.loads(out)
    assert TRACK in doc["env_ids"] and "smoke" in doc["suites"]
    assert "backstepping" in {b["name"] for b in doc["baselines"]}


def test_eval_table_and_json(capsys):
    kw = json.dumps({"duration": 2.0})
    argv = ["eval", "--policy", "backstepping", "--env", TRACK, "--env-kwargs", kw]
    argv += ["--episodes", "2", "--seed", "7"]
    rc, out, _ = _run(capsys, *argv)
    assert rc == 0
    assert "rmse_pos_ss" in out and "mean" in out and "95% lo" in out
    rc, out, _ = _run(capsys, *argv, "--json")
    assert rc == 0
    doc = json.loads(out)
    assert [e["seed"] for e in doc["episodes"]] == [7, 8]
    assert doc["summary"]["rmse_pos"]["lo"] <= doc["summary"]["rmse_pos"]["mean"]
    rc, out, _ = _run(
        capsys,
        "eval",
        "--policy",
        "backstepping",
        "--env",
        "nh_envs/Parking-v0",
        "--env-kwargs",
        kw,
        "--episodes",
        "1",
    )
    assert rc == 0 and "not applicable" in out


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["eval", "--policy", "backstepping", "--env", "nh_envs/Nope-v0"], "unknown env id"),
        (
            ["eval", "--policy", "backstepping", "--env", TRACK, "--env-kwargs", "{duration: 2"],
            "not valid JSON",
        ),
        (
            ["eval", "--policy", "backstepping", "--env", TRACK, "--env-kwargs", "[1, 2]"],
            "must be a JSON object",
        ),
        (
            ["eval", "--policy", "backstepping", "--env", TRACK, "--env-kwargs", '{"bogus": 1}'],
            "bogus",
        ),
        (["eval", "--policy", "backstepping", "--env", TRACK, "--env-kwargs", '{"dt": -1}'], "dt"),
        (["eval", "--policy", "no_such_policy", "--env", TRACK], "unknown policy"),
        (["bench", "--suite", "no_such_suite"], "unknown suite"),
        (["bench", "--suite", "missing_file.yaml"], "does not exist"),
        (["bench", "--suite", "smoke", "--policies", "no_such_policy"], "unknown policy"),
        (["bench", "--suite", "smoke", "--scenarios", "nope"], "unknown scenario"),
        (
            ["play", "--policy", "backstepping", "--env", TRACK, "--video", "out.avi"],
            ".gif or .mp4",
        ),
    ],
)
def test_clear_errors(capsys, argv, message):
    rc, out, err = _run(capsys, *argv)
    assert rc == 2
    assert message in err and "error:" in err
    assert "Traceback" not in err


def test_bad_arguments_are_argparse_errors(capsys):
    rc, _, err = _run(capsys, "eval", "--policy", "backstepping", "--env", TRACK, "--episodes", "0")
    assert rc == 2
    assert err.startswith("usage: nh-envs eval")
    assert err.splitlines()[-1] == (
        "error: argument --episodes: expected an integer >= 1, got 0 (see nh-envs eval --help)"
    )
    rc, _, err = _run(capsys, "frobnicate")
    assert rc == 2 and err.splitlines()[-1].startswith("error: argument")


@pytest.mark.parametrize("cmd", [None, "list", "eval", "bench", "play"])
def test_every_command_has_help(capsys, cmd):
    rc, out, _ = _run(capsys, *([cmd] if cmd else []), "--help")
    assert rc == 0
    assert "usage: nh-envs" in out
    assert "exit status:" in out and "130  interrupted" in out  # the epilog


def test_train_help_goes_to_the_trainer(capsys):
    pytest.importorskip("stable_baselines3")
    rc, out, _ = _run(capsys, "train", "--help")
    assert rc == 0 and "usage: nh-envs train" in out and "--overwrite" in out


def test_train_without_rl_extra_names_the_install(capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "torch", None)  # import torch -> ImportError
    rc, _, err = _run(capsys, "train", "--algo", "ppo")
    assert rc == 1 and "pip install 'nh-envs[rl]'" in err


def _play_video(capsys, path):
    """One second of backstepping on the tracking task, to ``path`` at 10 fps."""
    kw = '{"duration": 1.0}'
    argv = ["play", "--policy", "backstepping", "--env", TRACK, "--env-kwargs", kw]
    return _run(capsys, *argv, "--video", str(path), "--fps", "10")


def test_play_writes_a_gif(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("SDL_VIDEODRIVER", "dummy")
    out = tmp_path / "ep.gif"
    rc, stdout, err = _play_video(capsys, out)
    assert rc == 0, err
    from PIL import Image

    with Image.open(out) as im:
        assert im.n_frames >= 5 and im.size == (600, 600)


def test_play_writes_an_mp4(tmp_path, capsys, monkeypatch):
    """`--video x.mp4` needs no system ffmpeg: imageio-ffmpeg (the render extra) ships one."""
    imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg")
    monkeypatch.setenv("SDL_VIDEODRIVER", "dummy")
    monkeypatch.setenv("PATH", "")  # no ffmpeg on PATH: the wheel's own binary writes it
    out = tmp_path / "sub" / "ep.mp4"
    rc, stdout, err = _play_video(capsys, out)
    assert rc == 0, err
    assert "wrote" in stdout and "11 frames at 10 fps" in stdout
    data = out.read_bytes()
    assert len(data) > 1000 and data[4:8] == b"ftyp"  # an ISO media file: the ftyp box first
    assert b"moov" in data and b"mdat" in data
    # ffmpeg itself reads it back: 11 frames of 600 x 600
    reader = imageio_ffmpeg.read_frames(str(out))
    meta = next(reader)
    assert tuple(meta["size"]) == (600, 600)
    assert sum(1 for _ in reader) == 11


def test_bench_smoke_end_to_end(tmp_path, capsys):
    """`nh-envs bench --suite smoke`: CSV, Markdown (a row per policy and scenario, ranked),
    plots and run.json."""
    out = tmp_path / "results"
    rc, _, err = _run(
        capsys, "bench", "--suite", "smoke", "--policies", "all", "--out", str(out), "--n-jobs", "2"
    )
    assert rc == 0, err
    for name in (
        "leaderboard.csv",
        "leaderboard.md",
        "run.json",
        "plots/rmse_pos.png",
        "plots/rmse_pos_ss.png",
    ):
        assert (out / name).is_file(), name
    with open(out / "leaderboard.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    run = json.loads((out / "run.json").read_text())
    policies = [p["name"] for p in run["policies"]]
    scenarios = [sc.name for sc in get_suite("smoke")]
    assert {(r["scenario"], r["policy"]) for r in rows} == {
        (s, p) for s in scenarios for p in policies
    }
    ranked = [r for r in rows if r["status"] == "ok"]
    assert ranked and all(float(r["rank"]) >= 1 for r in ranked)
    for s in scenarios:  # some policy is clearly beaten by none: its rank is 1 + ½ its ties
        ranks = [float(r["rank"]) for r in ranked if r["scenario"] == s]
        assert not ranks or min(ranks) <= 1.0 + (len(ranks) - 1) / 2
    md = (out / "leaderboard.md").read_text()
    assert "mean rank" in md
    table = md.split("## Every metric")[1].split("\n## ")[0]
    for s in scenarios:
        for p in policies:
            assert f"| {s} | {p} |" in table
    plotted = {sc for sc in scenarios if any(r["scenario"] == sc for r in ranked)}
    for sc in plotted:
        for kind in ("trajectory", "error", "torque"):
            assert (out / "plots" / f"{sc}_{kind}.png").is_file()
    assert run["suite"] == "smoke" and run["seeds"] and run["versions"]["numpy"]
    assert "bench --suite smoke" in run["command"]
    assert "git_commit" in run and run["versions"]["gymnasium"]


def test_bench_overwrite_replaces_its_own_files_only(tmp_path, capsys):
    """A non-empty --out is refused before the run (naming the files in the way); with
    --overwrite the bench replaces its files and keeps the others."""
    out = tmp_path / "results"
    (out / "plots").mkdir(parents=True)
    (out / "leaderboard.csv").write_text("old")
    (out / "notes.txt").write_text("mine")
    (out / "plots" / "mine.png").write_bytes(b"mine")
    argv = ["bench", "--suite", "smoke", "--scenarios", "smoke_circle", "--policies"]
    argv += ["backstepping", "--out", str(out), "--no-plots", "--n-jobs", "1"]
    rc, _, err = _run(capsys, *argv)
    assert rc == 2 and "already holds leaderboard.csv" in err and "--overwrite" in err
    assert (out / "leaderboard.csv").read_text() == "old" and not (out / "run.json").exists()
    rc, _, err = _run(capsys, *argv, "--overwrite")
    assert rc == 0, err
    assert (out / "leaderboard.csv").read_text().startswith("scenario,group,policy")
    assert (out / "run.json").is_file() and (out / "leaderboard.md").is_file()
    assert (out / "notes.txt").read_text() == "mine"
    assert (out / "plots" / "mine.png").read_bytes() == b"mine"


def test_train_overwrite_replaces_its_own_files_only(tmp_path, capsys):
    yaml = pytest.importorskip("yaml")
    pytest.importorskip("stable_baselines3")
    cfg = {
        "algo": "ppo",
        "timesteps": 64,
        "n_envs": 1,
        "env_kwargs": {"duration": 0.5},
        "hyperparams": {"n_steps": 64, "batch_size": 64, "n_epochs": 1},
        "eval": {"freq": 0, "episodes": 1},
        "checkpoint_freq": 0,
    }
    (tmp_path / "c.yaml").write_text(yaml.safe_dump(cfg))
    out = tmp_path / "run"
    out.mkdir()
    (out / "card.json").write_text("old")
    (out / "notes.txt").write_text("mine")
    argv = ["train", "--algo", "ppo", "--config", str(tmp_path / "c.yaml"), "--out", str(out)]
    argv += ["--no-progress"]
    rc, _, err = _run(capsys, *argv)
    assert rc == 2 and "already holds card.json" in err
    assert (out / "card.json").read_text() == "old" and not (out / "model.safetensors").exists()
    rc, _, err = _run(capsys, *argv, "--overwrite")
    assert rc == 0, err
    assert json.loads((out / "card.json").read_text())["timesteps"] == 64
    assert (out / "model.safetensors").is_file() and (out / "notes.txt").read_text() == "mine"
