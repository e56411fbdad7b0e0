"""``nh-envs bench`` on Ray and its episodes file: the same numbers as local processes, a
killed worker retried, an interrupted or killed driver resumed with nothing lost.

The Ray tests share one local cluster of 2 CPUs (a module fixture) and run on one xdist worker
(group ``ray``, with the Tune sweep's tests). The episodes-file tests need no Ray.
"""

from __future__ import annotations

import csv
import json
import logging
import math
import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from nh_envs.bench.backends import LocalBackend, RayBackend, make_backend
from nh_envs.bench.cli import main
from nh_envs.bench.leaderboard import run_bench
from nh_envs.bench.policies import resolve_policies
from nh_envs.bench.report import write_csv
from nh_envs.bench.results_store import FILENAME, ResultsStore, read
from nh_envs.bench.suites import Scenario
from nh_envs.evaluation import iter_jobs

ROOT = Path(__file__).resolve().parents[1]
POLICIES = ["backstepping", "fierro_stabilization"]


def _scenarios() -> list[Scenario]:
    """Two tiny scenarios (1 s episodes): a circle on 2 seeds, parking on 1."""
    circle = {"reference": "circle", "radius": 1.0, "speed": 0.4, "duration": 1.0}
    return [
        Scenario("c", "nh_envs/Tracking-v0", circle, (1000, 1001), "reference"),
        Scenario("p", "nh_envs/Parking-v0", {"duration": 1.0}, (1000,), "parking"),
    ]


def _write_suite(path: Path, scenarios: list[Scenario]) -> str:
    path.write_text(json.dumps([sc.to_dict() for sc in scenarios]))
    return str(path)


def _csv_rows(path: Path) -> list[dict[str, str]]:
    with open(path, newline="") as fh:
        return [
            {k: v for k, v in r.items() if not k.startswith("step_cost_us")}
            for r in csv.DictReader(fh)
        ]


def _same_episodes(a: list[Any], b: list[Any]) -> None:
    """Every field but step_cost_us, bit for bit; the time series where both have them."""
    assert len(a) == len(b)
    for x, y in zip(a, b):
        assert (x.scenario, x.policy, x.seed, x.status, x.steps, x.reason) == (
            y.scenario,
            y.policy,
            y.seed,
            y.status,
            y.steps,
            y.reason,
        )
        mx = {k: v for k, v in x.metrics.items() if k != "step_cost_us"}
        my = {k: v for k, v in y.metrics.items() if k != "step_cost_us"}
        assert mx.keys() == my.keys()
        for k in mx:
            assert mx[k] == my[k] or (math.isnan(mx[k]) and math.isnan(my[k])), k
        if x.series is not None and y.series is not None:
            for k in x.series:
                np.testing.assert_array_equal(x.series[k], y.series[k])


@pytest.fixture(scope="module")
def local_run():
    """The reference: the tiny suite on the local backend (serial)."""
    specs = resolve_policies(POLICIES)
    return run_bench("t", _scenarios(), specs, backend=LocalBackend(1))


# -- the episodes file (no Ray) ----------------------------------------------------------------
def test_store_round_trip_partial_line_and_resume(tmp_path, local_run):
    specs = resolve_policies(POLICIES)
    jobs = iter_jobs(_scenarios(), specs, keep_series="none")
    res = local_run.episodes
    with ResultsStore.in_dir(tmp_path) as store:
        for job, ep in zip(jobs[:4], res[:4]):
            store.add(job, ep)
    path = tmp_path / FILENAME
    lines = path.read_text().splitlines()
    assert len(lines) == 4 and all(json.loads(line)["format"] == 1 for line in lines)
    # a killed writer leaves at most one partial last line: the reader skips it
    with open(path, "a") as fh:
        fh.write('{"format": 1, "job": "ab')
    assert len(read(path)) == 4
    with ResultsStore.in_dir(tmp_path, resume=True) as store:
        assert len(store) == 4
        got = [store.get(j) for j in jobs]
        # non-finite metrics and floats read back exactly; n/a episodes too
        for ep, back in zip(res[:4], got[:4]):
            assert back is not None and _nan_equal(back, ep)
        assert got[4:] == [None, None]
        store.add(jobs[4], res[4])  # appended after the partial line was cut off
    assert len(read(path)) == 5 and path.read_text().endswith("\n")
    # a damaged line in the middle is an error naming the file and line
    text = path.read_text().splitlines()
    text[1] = text[1][:10]
    path.write_text("\n".join(text) + "\n")
    with pytest.raises(ValueError, match=rf"{FILENAME}:2: not a JSON line"):
        ResultsStore.in_dir(tmp_path, resume=True)
    # without --resume the file starts afresh
    with ResultsStore.in_dir(tmp_path) as store:
        assert len(store) == 0
    assert path.read_text() == ""


def _nan_equal(a: Any, b: Any) -> bool:
    ra, rb = a.row(), b.row()
    return all(
        ra[k] == rb[k] or (isinstance(ra[k], float) and math.isnan(ra[k]) and math.isnan(rb[k]))
        for k in ra
    )


def test_local_resume_skips_finished_episodes(tmp_path, local_run, capsys):
    """`--resume` after a complete run runs nothing again (with --no-plots) and writes the same
    leaderboard; a changed scenario runs again."""
    suite = _write_suite(tmp_path / "suite.json", _scenarios())
    out = tmp_path / "out"
    argv = ["bench", "--suite", suite, "--policies", ",".join(POLICIES), "--out", str(out)]
    assert main([*argv, "--n-jobs", "1", "--no-plots"]) == 0
    first = _csv_rows(out / "leaderboard.csv")
    n = len(read(out / FILENAME))
    assert n == 9  # 6 policy episodes and the zero-torque reference's 3 (the score's scale)
    assert main([*argv, "--n-jobs", "1", "--no-plots", "--resume"]) == 0
    assert len(read(out / FILENAME)) == n  # nothing ran again
    assert _csv_rows(out / "leaderboard.csv") == first
    assert "9 of 9 episodes were read" in (out / "leaderboard.md").read_text()
    # with plots, the first seed of each pair runs again for its time series (not re-written)
    assert main([*argv, "--n-jobs", "1", "--resume"]) == 0
    assert len(read(out / FILENAME)) == n and (out / "plots" / "c_trajectory.png").is_file()
    assert "7 of 9 episodes were read" in (out / "leaderboard.md").read_text()
    changed = _scenarios()
    changed[1] = Scenario("p", "nh_envs/Parking-v0", {"duration": 1.5}, (1000,), "parking")
    _write_suite(tmp_path / "suite.json", changed)
    assert main([*argv, "--n-jobs", "1", "--no-plots", "--resume"]) == 0
    assert len(read(out / FILENAME)) == n + 3  # the parking row's episodes ran again (2 + ref)
    capsys.readouterr()


def test_ray_backend_without_ray_names_the_install(monkeypatch, tmp_path, capsys):
    monkeypatch.setitem(sys.modules, "ray", None)  # `import ray` raises ImportError
    with pytest.raises(ImportError, match=r"pip install 'nh-envs\[ray\]'"):
        make_backend("ray", n_jobs=1)
    suite = _write_suite(tmp_path / "suite.json", _scenarios())
    out = str(tmp_path / "out")
    argv = ["bench", "--suite", suite, "--policies", "backstepping", "--out", out]
    rc = main([*argv, "--backend", "ray"])
    err = capsys.readouterr().err
    assert rc == 1 and "pip install 'nh-envs[ray]'" in err  # a missing optional package
    with pytest.raises(ValueError, match="--address is for --backend ray"):
        make_backend("local", address="auto")


# -- on a local Ray cluster ------------------------------------------------------------------
@pytest.fixture(scope="module")
def cluster():
    """One local Ray cluster of 2 CPUs for the module; yields its address."""
    ray = pytest.importorskip("ray")
    ray.init(num_cpus=2, include_dashboard=False, logging_level=logging.WARNING)
    ray.cloudpickle.register_pickle_by_value(sys.modules[__name__])  # DieOnce, to the workers
    try:
        yield ray.get_runtime_context().gcs_address
    finally:
        ray.shutdown()


@dataclass(frozen=True)
class DieOnce:
    """A policy factory that is ``inner``, except that the first build anywhere (the first to
    create ``marker``) kills its own worker process."""

    inner: Any
    marker: str

    @property
    def name(self) -> str:
        return self.inner.name

    @property
    def observation_mode(self) -> str:
        return self.inner.observation_mode

    @property
    def tasks(self) -> Any:
        return self.inner.tasks

    def build(self, env: Any) -> Any:
        try:
            fd = os.open(self.marker, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
        except FileExistsError:
            return self.inner.build(env)
        os.close(fd)
        os._exit(1)


@pytest.mark.xdist_group("ray")
def test_ray_gives_the_local_numbers_and_retries_a_killed_worker(cluster, tmp_path, local_run):
    specs = resolve_policies(POLICIES)
    marker = tmp_path / "died"
    dying = [DieOnce(specs[0], str(marker)), specs[1]]
    with RayBackend(max_retries=2) as backend, ResultsStore.in_dir(tmp_path) as store:
        far = run_bench("t", _scenarios(), dying, backend=backend, store=store)
    assert marker.is_file()  # a worker died on its first attempt ...
    assert not far.errors  # ... and Ray ran that task again
    _same_episodes(local_run.episodes, far.episodes)
    write_csv(local_run.entries, str(tmp_path / "local.csv"))
    write_csv(far.entries, str(tmp_path / "ray.csv"))
    assert _csv_rows(tmp_path / "local.csv") == _csv_rows(tmp_path / "ray.csv")
    assert len(read(tmp_path / FILENAME)) == 9  # with the zero-torque reference's 3


def _driver(argv: list[str], out: Path, lines: int) -> subprocess.Popen:
    """``nh-envs ARGV`` in a new process, once ``out/episodes.jsonl`` has ``lines`` lines."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen(
        [sys.executable, "-m", "nh_envs.bench.cli", *argv],
        cwd=ROOT,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    path = out / FILENAME
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None:
        if path.is_file() and path.read_text().count("\n") >= lines:
            break
        time.sleep(0.02)
    return proc


@pytest.mark.xdist_group("ray")
def test_interrupted_and_killed_driver_resume_with_nothing_lost(cluster, tmp_path, capsys):
    """Ctrl-C, then a SIGKILL of the driver: the episodes file stays valid; --resume finishes
    the bench, running each episode once, with the numbers of an uninterrupted run."""
    long = [
        Scenario(
            "long",
            "nh_envs/Tracking-v0",
            {"reference": "lemniscate", "duration": 12.0},
            tuple(range(1000, 1016)),
            "reference",
        )
    ]
    suite = _write_suite(tmp_path / "suite.json", long)
    out = tmp_path / "out"
    argv = ["bench", "--suite", suite, "--policies", "backstepping", "--out", str(out)]
    argv += ["--no-plots", "--backend", "ray"]
    first = _driver([*argv, "--address", cluster], out, lines=2)
    first.send_signal(signal.SIGINT)
    _, err = first.communicate(timeout=60)
    assert first.returncode == 130, err
    assert "rerun with --resume" in err
    n1 = len(read(out / FILENAME))
    assert 2 <= n1 < 32  # 16 seeds x (backstepping + the zero-torque reference)
    second = _driver([*argv, "--address", cluster, "--resume"], out, lines=n1 + 2)
    second.kill()
    second.communicate(timeout=60)
    n2 = len(read(out / FILENAME))
    assert n1 <= n2 < 32
    with open(out / FILENAME, "a") as fh:  # as a write cut short by the kill would leave it
        fh.write('{"format": 1, "job": "0123')
    assert main([*argv, "--resume"]) == 0  # joins the session of this process
    recs = read(out / FILENAME)
    assert len(recs) == 32 == len({r["job"] for r in recs})  # every episode exactly once
    md = (out / "leaderboard.md").read_text()
    assert f"{n2} of 32 episodes were read" in md
    ref = tmp_path / "ref"
    ref_argv = ["bench", "--suite", suite, "--policies", "backstepping", "--out", str(ref)]
    assert main([*ref_argv, "--no-plots", "--n-jobs", "1"]) == 0
    assert _csv_rows(out / "leaderboard.csv") == _csv_rows(ref / "leaderboard.csv")
    capsys.readouterr()


def test_the_bench_layer_imports_ray_lazily():
    code = (
        "import sys, nh_envs.bench.cli, nh_envs.bench.backends, nh_envs.bench.leaderboard; "
        "sys.exit('ray' in sys.modules)"
    )
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
