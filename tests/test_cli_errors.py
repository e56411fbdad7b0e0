"""Bad invocations of every ``nh-envs`` command: one ``error: ...`` line, a non-zero exit status
and no traceback (exit 2: invalid input; 1: the command could not finish; see ``nh-envs
--help``). Most cases run in-process through ``main(argv)``; a few in a real process."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import pytest

from nh_envs.bench.cli import main

TRACK = "nh_envs/Tracking-v0"
REPO = Path(__file__).resolve().parents[1]
SHIPPED = REPO / "agents" / "pretrained" / "ppo_tracking"
EVAL = ("eval", "--policy", "backstepping", "--env", TRACK)
PLAY = ("play", "--policy", "backstepping", "--env", TRACK)
BENCH = ("bench", "--suite", "smoke", "--policies", "backstepping")

Setup = Callable[[Path, pytest.MonkeyPatch], None]


@dataclass(frozen=True)
class Case:
    """``argv`` (an argument ``@/x`` is the path ``x`` in the test's folder), the exit status,
    a piece of the error line, and what to prepare first."""

    name: str
    argv: tuple[str, ...]
    status: int
    message: str
    setup: Setup | None = None


# -- what some cases prepare ------------------------------------------------------------------
def _file(rel: str, text: str = "") -> Setup:
    def setup(tmp: Path, mp: pytest.MonkeyPatch) -> None:
        p = tmp / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(text)

    return setup


def _dir(rel: str) -> Setup:
    def setup(tmp: Path, mp: pytest.MonkeyPatch) -> None:
        (tmp / rel).mkdir(parents=True, exist_ok=True)

    return setup


def _both(*setups: Setup) -> Setup:
    def setup(tmp: Path, mp: pytest.MonkeyPatch) -> None:
        for s in setups:
            s(tmp, mp)

    return setup


def _no_display(tmp: Path, mp: pytest.MonkeyPatch) -> None:
    if sys.platform in ("darwin", "win32", "cygwin"):
        pytest.skip("macOS and Windows always have a display")
    for var in ("DISPLAY", "WAYLAND_DISPLAY", "SDL_VIDEODRIVER"):
        mp.delenv(var, raising=False)


def _missing_module(*names: str) -> Setup:
    def setup(tmp: Path, mp: pytest.MonkeyPatch) -> None:
        for n in names:
            mp.setitem(sys.modules, n, None)  # import n -> ImportError

    return setup


def _no_ffmpeg(tmp: Path, mp: pytest.MonkeyPatch) -> None:
    mp.setitem(sys.modules, "imageio_ffmpeg", None)
    mp.setattr(shutil, "which", lambda name, *a, **k: None)


def _read_only(rel: str) -> Setup:
    """``rel`` is made and reported unwritable (root writes anywhere: os.access is patched)."""

    def setup(tmp: Path, mp: pytest.MonkeyPatch) -> None:
        target = tmp / rel
        target.mkdir(parents=True, exist_ok=True)
        real = os.access

        def access(path, mode, *a, **k):
            if os.path.abspath(path) == str(target) and mode & os.W_OK:
                return False
            return real(path, mode, *a, **k)

        mp.setattr(os, "access", access)

    return setup


def _agent(rel: str, **card_changes: object) -> Setup:
    """An agent directory: the shipped ppo_tracking with fields of its card.json replaced."""

    def setup(tmp: Path, mp: pytest.MonkeyPatch) -> None:
        pytest.importorskip("stable_baselines3")
        d = tmp / rel
        shutil.copytree(SHIPPED, d)
        card = json.loads((d / "card.json").read_text())
        card.update(card_changes)
        (d / "card.json").write_text(json.dumps(card))

    return setup


def _corrupt_card(rel: str) -> Setup:
    def setup(tmp: Path, mp: pytest.MonkeyPatch) -> None:
        pytest.importorskip("stable_baselines3")
        shutil.copytree(SHIPPED, tmp / rel)
        (tmp / rel / "card.json").write_text('{"format": 1, "algo": ')

    return setup


def _needs_rl(tmp: Path, mp: pytest.MonkeyPatch) -> None:
    pytest.importorskip("stable_baselines3")


def _train(name: str, args: tuple[str, ...], message: str, *setups: Setup) -> Case:
    """``nh-envs train --algo ppo ARGS`` (``--out`` in the test's folder unless ARGS give one)."""
    out = () if "--out" in args else ("--out", "@/o")
    argv = ("train", "--algo", "ppo", *args, *out)
    return Case(f"train-{name}", argv, 2, message, _both(_needs_rl, *setups))


_BAD_YAML = "scenarios:\n  - name: a\n    env_id: [\n"
_SUITE_BAD_KWARG = (
    "scenarios:\n  - name: a\n    env_id: nh_envs/Tracking-v0\n    env_kwargs: {dt: -1}\n"
    "    seeds: [1]\n"
)

CASES = [
    # -- any command ------------------------------------------------------------------------
    Case("no-command", (), 2, "arguments are required"),
    Case("unknown-command", ("frobnicate",), 2, "invalid choice"),
    Case("list-extra-argument", ("list", "extra"), 2, "unrecognized arguments"),
    Case("list-unknown-option", ("list", "--bogus"), 2, "unrecognized arguments"),
    # -- eval -------------------------------------------------------------------------------
    Case("eval-negative-seed", (*EVAL, "--seed", "-1"), 2, "--seed: expected an integer >= 0"),
    Case("eval-seed-not-int", (*EVAL, "--seed", "abc"), 2, "--seed"),
    Case("eval-zero-episodes", (*EVAL, "--episodes", "0"), 2, "integer >= 1"),
    Case("eval-float-episodes", (*EVAL, "--episodes", "1.5"), 2, "integer >= 1"),
    Case("eval-zero-jobs", (*EVAL, "--n-jobs", "0"), 2, "--n-jobs"),
    Case("eval-no-env", ("eval", "--policy", "backstepping"), 2, "--env"),
    Case("eval-unknown-env", ("eval", "--policy", "backstepping", "--env", "x/No-v0"), 2, "env id"),
    Case("eval-unknown-policy", ("eval", "--policy", "nope", "--env", TRACK), 2, "unknown policy"),
    Case("eval-bad-json", (*EVAL, "--env-kwargs", "{duration: 2"), 2, "not valid JSON"),
    Case("eval-json-list", (*EVAL, "--env-kwargs", "[1, 2]"), 2, "must be a JSON object"),
    Case("eval-unknown-kwarg", (*EVAL, "--env-kwargs", '{"bogus": 1}'), 2, "bogus"),
    Case("eval-negative-dt", (*EVAL, "--env-kwargs", '{"dt": -1}'), 2, "dt"),
    Case("eval-unknown-plant", (*EVAL, "--env-kwargs", '{"plant": "nope"}'), 2, "plant"),
    Case("eval-bad-render-mode", (*EVAL, "--env-kwargs", '{"render_mode": "x"}'), 2, "render"),
    Case("eval-missing-kwargs-file", (*EVAL, "--env-kwargs", "@/kw.json"), 2, "no such file"),
    Case(
        "eval-malformed-kwargs-file",
        (*EVAL, "--env-kwargs", "@/kw.json"),
        2,
        "not valid JSON",
        _file("kw.json", "{oops"),
    ),
    Case(
        "eval-human-without-display",
        (*EVAL, "--env-kwargs", '{"render_mode": "human"}', "--episodes", "1"),
        1,
        "no display",
        _no_display,
    ),
    Case("eval-missing-agent-dir", ("eval", "--policy", "@/nope/", "--env", TRACK), 2, "unknown"),
    Case(
        "eval-agent-without-card",
        ("eval", "--policy", "@/agent", "--env", TRACK),
        2,
        "card.json",
        _both(_needs_rl, _dir("agent")),
    ),
    Case(
        "eval-card-versions-string",
        ("eval", "--policy", "@/agent", "--env", TRACK),
        2,
        "versions must be a dict",
        _agent("agent", versions="2.9.2"),
    ),
    Case(
        "eval-card-normalize-string",
        ("eval", "--policy", "@/agent", "--env", TRACK),
        2,
        "normalize must be a bool",
        _agent("agent", normalize="yes"),
    ),
    Case(
        "eval-card-not-json",
        ("eval", "--policy", "@/agent", "--env", TRACK),
        2,
        "corrupt",
        _corrupt_card("agent"),
    ),
    # -- bench ------------------------------------------------------------------------------
    Case("bench-unknown-suite", ("bench", "--suite", "nope"), 2, "unknown suite"),
    Case("bench-missing-suite-file", ("bench", "--suite", "@/s.yaml"), 2, "does not exist"),
    Case(
        "bench-malformed-yaml",
        ("bench", "--suite", "@/s.yaml", "--out", "@/o"),
        2,
        "invalid YAML",
        _file("s.yaml", _BAD_YAML),
    ),
    Case(
        "bench-malformed-json",
        ("bench", "--suite", "@/s.json", "--out", "@/o"),
        2,
        "invalid JSON",
        _file("s.json", '{"scenarios": ['),
    ),
    Case(
        "bench-suite-row-without-env",
        ("bench", "--suite", "@/s.yaml", "--out", "@/o"),
        2,
        "env_id",
        _file("s.yaml", "scenarios:\n  - name: a\n"),
    ),
    Case(
        "bench-suite-bad-kwarg",
        ("bench", "--suite", "@/s.yaml", "--out", "@/o"),
        2,
        "dt must be > 0",
        _file("s.yaml", _SUITE_BAD_KWARG),
    ),
    Case("bench-unknown-policy", ("bench", "--suite", "smoke", "--policies", "nope"), 2, "nope"),
    Case("bench-empty-policies", ("bench", "--suite", "smoke", "--policies", ","), 2, "empty"),
    Case("bench-unknown-scenario", (*BENCH, "--scenarios", "nope"), 2, "unknown scenario"),
    Case("bench-empty-scenarios", (*BENCH, "--scenarios", ","), 2, "names no scenario"),
    Case("bench-zero-jobs", (*BENCH, "--n-jobs", "0"), 2, "--n-jobs"),
    Case("bench-out-is-file", (*BENCH, "--out", "@/f"), 2, "is a file", _file("f", "mine")),
    Case(
        "bench-out-is-file-overwrite",
        (*BENCH, "--out", "@/f", "--overwrite"),
        2,
        "is a file",
        _file("f", "mine"),
    ),
    Case(
        "bench-out-holds-results",
        (*BENCH, "--out", "@/o"),
        2,
        "already holds leaderboard.csv, run.json",
        _both(_file("o/leaderboard.csv"), _file("o/run.json"), _file("o/notes.txt")),
    ),
    Case(
        "bench-out-holds-other-files",
        (*BENCH, "--out", "@/o"),
        2,
        "not empty (it holds notes.txt, thesis)",
        _both(_file("o/notes.txt"), _dir("o/thesis")),
    ),
    Case(
        "bench-overwrite-dir-in-the-way",
        (*BENCH, "--out", "@/o", "--overwrite"),
        2,
        "is a directory",
        _dir("o/run.json"),
    ),
    Case(
        "bench-overwrite-plots-is-a-file",
        (*BENCH, "--out", "@/o", "--overwrite"),
        2,
        "in the way",
        _file("o/plots", "not a folder"),
    ),
    Case("bench-out-under-a-file", (*BENCH, "--out", "@/f/sub"), 2, "cannot create", _file("f")),
    Case(
        "bench-out-unwritable-parent",
        (*BENCH, "--out", "@/ro/sub"),
        2,
        "not writable",
        _read_only("ro"),
    ),
    Case(
        "bench-out-unwritable",
        (*BENCH, "--out", "@/ro", "--overwrite"),
        2,
        "not writable",
        _read_only("ro"),
    ),
    Case(
        "bench-plots-without-matplotlib",
        (*BENCH, "--out", "@/o"),
        1,
        "nh-envs[plots]",
        _missing_module("matplotlib"),
    ),
    Case(
        "bench-corrupt-agent",
        ("bench", "--suite", "smoke", "--policies", "@/agent,backstepping", "--out", "@/o"),
        2,
        "versions must be a dict",
        _agent("agent", versions="2.9.2"),
    ),
    # -- play -------------------------------------------------------------------------------
    Case("play-bad-video-extension", (*PLAY, "--video", "@/out.avi"), 2, ".gif or .mp4"),
    Case("play-video-is-a-dir", (*PLAY, "--video", "@/v.mp4"), 2, "directory", _dir("v.mp4")),
    Case("play-video-under-a-file", (*PLAY, "--video", "@/f/v.gif"), 2, "cannot write", _file("f")),
    Case("play-zero-fps", (*PLAY, "--video", "@/v.gif", "--fps", "0"), 2, "--fps"),
    Case("play-nan-fps", (*PLAY, "--video", "@/v.gif", "--fps", "nan"), 2, "--fps"),
    Case("play-negative-seed", (*PLAY, "--seed", "-3"), 2, "--seed"),
    Case("play-sets-render-mode", (*PLAY, "--env-kwargs", '{"render_mode": "human"}'), 2, "render"),
    Case("play-without-display", PLAY, 1, "no display", _no_display),
    Case("play-mp4-without-ffmpeg", (*PLAY, "--video", "@/v.mp4"), 1, "imageio-ffmpeg", _no_ffmpeg),
    Case(
        "play-not-applicable",
        ("play", "--policy", "backstepping", "--env", "nh_envs/Parking-v0", "--video", "@/v.gif"),
        2,
        "cannot run",
    ),
    # -- train (needs the rl extra but the last) --------------------------------------------
    Case("train-no-algo", ("train",), 2, "--algo", _needs_rl),
    Case("train-unknown-algo", ("train", "--algo", "a2c"), 2, "invalid choice", _needs_rl),
    _train("negative-seed", ("--seed", "-1"), "--seed"),
    _train("zero-steps", ("--timesteps", "0"), "--timesteps: expected an integer >= 1"),
    _train("text-steps", ("--timesteps", "ten"), "'ten'"),
    _train("zero-envs", ("--n-envs", "0"), "--n-envs"),
    _train("unknown-env", ("--env", "x/No-v0"), "unknown env id"),
    _train("bad-json", ("--env-kwargs", "{x"), "not valid JSON"),
    _train("json-list", ("--env-kwargs", "[1]"), "must be a JSON object"),
    _train("missing-config", ("--config", "@/c.yaml"), "no such file"),
    _train("malformed-config", ("--config", "@/c.yaml"), "invalid YAML", _file("c.yaml", "a: [\n")),
    _train(
        "config-unknown-key",
        ("--config", "@/c.yaml"),
        "bogus",
        _file("c.yaml", "algo: ppo\nbogus: 1\n"),
    ),
    _train(
        "config-of-another-algo",
        ("--config", "@/c.yaml"),
        "is for algo 'sac'",
        _file("c.yaml", "algo: sac\n"),
    ),
    _train(
        "config-bad-normalize",
        ("--config", "@/c.yaml"),
        "normalize",
        _file("c.yaml", "algo: ppo\nnormalize: yes\n"),
    ),
    _train("out-is-file", ("--out", "@/f"), "is a file", _file("f")),
    _train("out-is-file-overwrite", ("--out", "@/f", "--overwrite"), "is a file", _file("f")),
    _train(
        "out-holds-a-model",
        ("--out", "@/o"),
        "already holds model.safetensors, card.json",
        _file("o/model.safetensors"),
        _file("o/card.json"),
        _file("o/notes.txt"),
    ),
    _train(
        "out-holds-other-files",
        ("--out", "@/o"),
        "not empty (it holds notes.txt)",
        _file("o/notes.txt"),
    ),
    _train(
        "overwrite-dir-in-the-way",
        ("--out", "@/o", "--overwrite"),
        "in the way",
        _dir("o/card.json"),
    ),
    _train("out-under-a-file", ("--out", "@/f/o"), "cannot create", _file("f")),
    _train("scale-without-residual", ("--residual-scale", "0.5"), "needs --residual"),
    _train(
        "scale-too-large",
        ("--residual", "backstepping", "--residual-scale", "99"),
        "--residual-scale: expected a number in [0, 2]",
    ),
    _train("scale-nan", ("--residual-scale", "nan"), "'nan'"),
    Case(
        "train-without-rl-extra",
        ("train", "--algo", "ppo"),
        1,
        "pip install 'nh-envs[rl]'",
        _missing_module("torch"),
    ),
]

#: these run in a real process as well (``python -m nh_envs.bench.cli``, cwd the repository;
#: none imports torch, which takes seconds)
SUBPROCESS = (
    "unknown-command",
    "eval-negative-seed",
    "bench-malformed-yaml",
    "bench-out-is-file",
    "bench-out-holds-results",
    "eval-human-without-display",
)


def _argv(case: Case, tmp: Path) -> list[str]:
    return [str(tmp / a[2:]) if a.startswith("@/") else a for a in case.argv]


def _check(case: Case, status: int, out: str, err: str) -> None:
    lines = err.splitlines()
    assert status != 0 and status == case.status, (status, err)
    assert lines and lines[-1].startswith("error:"), err
    assert case.message in lines[-1], (case.message, lines[-1])
    assert "Traceback" not in out + err


def test_the_table_is_large(capsys):
    names = [c.name for c in CASES]
    assert len(names) == len(set(names))
    assert len(CASES) >= 40 and set(SUBPROCESS) <= set(names)
    with capsys.disabled():
        print(f"\n{len(CASES)} bad invocations ({len(SUBPROCESS)} also in a subprocess)")


@pytest.mark.parametrize("case", CASES, ids=lambda c: c.name)
def test_bad_invocation(case, tmp_path, monkeypatch, capsys):
    monkeypatch.delenv("NH_ENVS_DEBUG", raising=False)
    monkeypatch.chdir(tmp_path)  # nothing lands in the repository (train's default --out)
    if case.setup is not None:
        case.setup(tmp_path, monkeypatch)
    capsys.readouterr()
    status = main(_argv(case, tmp_path))
    out, err = capsys.readouterr()
    _check(case, status, out, err)


@pytest.mark.parametrize("name", SUBPROCESS)
def test_bad_invocation_in_a_process(name, tmp_path, monkeypatch):
    case = next(c for c in CASES if c.name == name)
    env = {k: v for k, v in os.environ.items() if k != "NH_ENVS_DEBUG"}
    if case.setup is _no_display:
        for var in ("DISPLAY", "WAYLAND_DISPLAY", "SDL_VIDEODRIVER"):
            env.pop(var, None)
    elif case.setup is not None:
        case.setup(tmp_path, monkeypatch)
    proc = subprocess.run(
        [sys.executable, "-m", "nh_envs.bench.cli", *_argv(case, tmp_path)],
        cwd=REPO,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    _check(case, proc.returncode, proc.stdout, proc.stderr)


def test_debug_shows_the_traceback(monkeypatch, tmp_path):
    monkeypatch.setenv("NH_ENVS_DEBUG", "1")
    with pytest.raises(ValueError, match="unknown policy"):
        main(["eval", "--policy", "nope", "--env", TRACK])


def test_an_internal_error_names_the_debug_switch(monkeypatch, capsys):
    from nh_envs.bench.cli import cmd_list

    def broken(args, argv):
        raise AttributeError("'NoneType' object has no attribute 'x'")

    monkeypatch.delenv("NH_ENVS_DEBUG", raising=False)
    monkeypatch.setattr(cmd_list, "run", broken)
    assert main(["list"]) == 1
    err = capsys.readouterr().err
    assert err.splitlines()[-1] == (
        "error: internal error: AttributeError: 'NoneType' object has no attribute 'x' "
        "(run with NH_ENVS_DEBUG=1 for the traceback)"
    )


def test_interrupted(monkeypatch, capsys):
    from nh_envs.bench.cli import cmd_list

    def interrupted(args, argv):
        raise KeyboardInterrupt

    monkeypatch.setattr(cmd_list, "run", interrupted)
    assert main(["list"]) == 130
    assert capsys.readouterr().err.splitlines()[-1] == "error: interrupted"
