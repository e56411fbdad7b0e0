"""``nh-envs compare RUN SNAPSHOT``: cell by cell within tolerance, exit 0 / 1 / 2."""

from __future__ import annotations

import csv
import json
import shutil
from pathlib import Path

import pytest

from nh_envs.bench.cli import main
from nh_envs.bench.compare import EXACT, IGNORED, compare_dirs, tolerance

SNAPSHOT = Path(__file__).resolve().parents[1] / "docs" / "results"


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory) -> Path:
    """A real bench output: two baselines on one smoke scenario (seconds)."""
    out = tmp_path_factory.mktemp("bench") / "run"
    rc = main(
        [
            "bench",
            "--suite",
            "smoke",
            "--scenarios",
            "smoke_circle",
            "--policies",
            "backstepping,kinematic_pi",
            "--no-plots",
            "--n-jobs",
            "1",
            "--out",
            str(out),
        ]
    )
    assert rc == 0
    return out


def _rows(d: Path) -> tuple[list[str], list[dict[str, str]]]:
    with open(d / "leaderboard.csv", newline="") as fh:
        r = csv.DictReader(fh)
        return list(r.fieldnames or []), list(r)


def _write(d: Path, cols: list[str], rows: list[dict[str, str]]) -> None:
    with open(d / "leaderboard.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, cols)
        w.writeheader()
        w.writerows(rows)


def _copy(src: Path, dst: Path) -> Path:
    shutil.copytree(src, dst)
    return dst


def test_a_run_against_itself_is_within_tolerance(tiny_run, capsys):
    assert main(["compare", str(tiny_run), str(tiny_run)]) == 0
    out = capsys.readouterr().out
    assert "within tolerance" in out and "2 rows" in out and " 0 beyond" in out
    assert main(["compare", str(SNAPSHOT), str(SNAPSHOT)]) == 0  # the committed snapshot
    out = capsys.readouterr().out  # the snapshot holds episodes.jsonl: statuses compared too
    assert " 0 beyond" in out and "episode statuses not compared" not in out


def test_one_cell_doubled_exits_1_and_names_the_cell(tiny_run, tmp_path, capsys):
    other = _copy(tiny_run, tmp_path / "other")
    cols, rows = _rows(other)
    row = next(r for r in rows if r["policy"] == "kinematic_pi")
    row["rmse_pos_ss_mean"] = repr(2 * float(row["rmse_pos_ss_mean"]))
    _write(other, cols, rows)
    assert main(["compare", str(other), str(tiny_run)]) == 1
    out = capsys.readouterr().out
    assert "1 of " in out and "cells beyond tolerance, in 1 rows" in out, out
    assert "kinematic_pi / smoke_circle" in out and "rmse_pos_ss_mean" in out, out
    assert "backstepping /" not in out
    # a looser --rtol lets it through; the exact columns stay exact
    assert main(["compare", str(other), str(tiny_run), "--rtol", "1.5"]) == 0
    capsys.readouterr()


def test_exact_columns_and_tolerances(tiny_run, tmp_path):
    cols, rows = _rows(tiny_run)
    assert {c for c in cols if c.startswith("step_cost_us")} <= IGNORED
    assert tolerance("failed").exact and tolerance("success_mean").exact
    assert tolerance("rank").exact and tolerance("some_new_column").exact
    t = tolerance("rmse_pos_ss_lo")
    assert (t.rtol, t.atol, t.exact) == (1e-3, 1e-9, False)
    assert tolerance("saturation_mean").atol == 1e-3
    for column in ("rmse_pos_ss_iqm", "rmse_pos_ss_iqm_lo", "rmse_pos_ss_iqm_hi"):  # the IQM
        assert (tolerance(column).rtol, tolerance(column).exact) == (1e-3, False)
    other = _copy(tiny_run, tmp_path / "o")
    r = rows[0]
    base = float(r["rmse_pos_mean"])
    r["rmse_pos_mean"] = repr(base * (1 + 5e-4))  # within 1e-3
    r["step_cost_us_mean"] = "1e9"  # ignored
    r["reason"] = "anything"  # ignored
    _write(other, cols, rows)
    assert compare_dirs(str(other), str(tiny_run)).ok
    r["rmse_pos_mean"] = repr(base * (1 + 5e-3))  # beyond
    r["failed"] = "1"  # exact: a flip of an outcome
    _write(other, cols, rows)
    res = compare_dirs(str(other), str(tiny_run))
    assert sorted(c.column for c in res.beyond) == ["failed", "rmse_pos_mean"]
    assert {c for c in EXACT if c in cols} >= {"failed", "episodes", "status", "rank"}


def test_episodes_whose_status_differs_are_listed(tiny_run, tmp_path, capsys):
    other = _copy(tiny_run, tmp_path / "other")
    lines = (other / "episodes.jsonl").read_text().splitlines()
    rec = json.loads(lines[0])
    rec["status"], rec["reason"] = "failed", "lost the reference (5.04 m > 5 m)"
    lines[0] = json.dumps(rec)
    (other / "episodes.jsonl").write_text("\n".join(lines) + "\n")
    assert main(["compare", str(other), str(tiny_run)]) == 1
    out = capsys.readouterr().out
    assert "1 episode(s) whose status differs" in out, out
    assert rec["policy"] in out and str(rec["seed"]) in out and "lost the reference" in out


@pytest.mark.parametrize(
    ("case", "match"),
    [
        ("missing", "does not exist"),
        ("file", "is a file, not a directory"),
        ("empty", "has no leaderboard.csv"),
        ("row", "different (scenario, policy) rows"),
        ("column", "different columns"),
        ("ragged", "has not"),
        ("repeat", "repeats"),
    ],
)
def test_bad_arguments_exit_2_with_one_error_line(tiny_run, tmp_path, capsys, case, match):
    bad = tmp_path / "bad"
    if case == "file":
        bad.write_text("x")
    elif case == "empty":
        bad.mkdir()
    elif case != "missing":
        _copy(tiny_run, bad)
        cols, rows = _rows(bad)
        if case == "row":
            _write(bad, cols, rows[:1])
        elif case == "column":
            _write(bad, cols[:-1], [{k: r[k] for k in cols[:-1]} for r in rows])
        elif case == "repeat":
            _write(bad, cols, [rows[0], rows[0], *rows[1:]])
        else:
            text = (bad / "leaderboard.csv").read_text().splitlines()
            text[1] = ",".join(text[1].split(",")[:5])
            (bad / "leaderboard.csv").write_text("\n".join(text) + "\n")
    assert main(["compare", str(bad), str(tiny_run)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and match in err[0], err


@pytest.mark.parametrize(
    "argv", [[], ["one"], ["a", "b", "--rtol", "-1"], ["a", "b", "--atol", "x"]]
)
def test_usage_errors_exit_2(argv, capsys):
    assert main(["compare", *argv]) == 2
    assert "error: " in capsys.readouterr().err


def test_run_json_records_what_decides_the_last_bits(tiny_run):
    import numpy as np

    num = json.loads((tiny_run / "run.json").read_text())["numerics"]
    assert num["cpu"]["model"] and isinstance(num["cpu"]["simd_flags"], list)
    assert num["numpy"]["version"] == np.__version__
    assert set(num["numpy"]["dispatch_enabled"]) <= set(num["numpy"]["dispatch"])
    assert isinstance(num["env"], dict)
    try:
        import importlib.metadata as md

        torch_version = md.version("torch")
    except md.PackageNotFoundError:
        assert num["torch"] is None
    else:
        assert num["torch"]["version"] == torch_version
        cap = num["torch"]["capability"]  # DEFAULT, AVX2, AVX512 (x86), SVE256 (arm) ...
        assert isinstance(cap, str) and cap, num["torch"]


def test_numerics_reads_the_dispatch_settings_and_imports_no_torch():
    import os
    import subprocess
    import sys

    pytest.importorskip("torch")
    code = (
        "import json, sys; from nh_envs.bench.numerics import numerics; n = numerics(); "
        "print(json.dumps([n['torch']['capability'], n['env'], 'torch' in sys.modules]))"
    )
    root = str(Path(__file__).resolve().parents[1])
    env = dict(os.environ, ATEN_CPU_CAPABILITY="default", PYTHONPATH=root)
    out = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
    ).stdout
    cap, settings, loaded = json.loads(out.strip().splitlines()[-1])
    assert cap == "DEFAULT" and settings["ATEN_CPU_CAPABILITY"] == "default"
    assert not loaded  # nh_envs never imports torch: the probe ran in a subprocess
