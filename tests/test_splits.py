"""The dev and test splits (docs/benchmarks.md, "Splits"): same groups and families, new
instances, no shared (reference instance, seed) pair, and the committed test file is what
benchmarks/make_test_split.py draws."""

from __future__ import annotations

import importlib.util
import json
from collections import Counter
from pathlib import Path

import pytest

from nh_envs.bench.suites import get_suite

ROOT = Path(__file__).resolve().parent.parent


def _key(sc, seed):
    return json.dumps([sc.env_id, sc.env_kwargs, seed], sort_keys=True)


def test_dev_is_the_default_suite():
    assert [s.to_dict() for s in get_suite("dev")] == [s.to_dict() for s in get_suite("default")]


def test_test_split_has_the_dev_groups_and_no_shared_pair():
    dev, test = get_suite("dev"), get_suite("test", check_envs=False)
    assert Counter(s.group for s in dev) == Counter(s.group for s in test)
    assert Counter(s.env_id for s in dev) == Counter(s.env_id for s in test)
    dev_pairs = {_key(sc, s) for sc in dev for s in sc.seeds}
    test_pairs = {_key(sc, s) for sc in test for s in sc.seeds}
    assert not dev_pairs & test_pairs
    # stronger: no evaluation seed in common, and every row with a shape or perturbation
    # parameter has new values (parking rows differ by their seeded start only)
    assert not {s for sc in dev for s in sc.seeds} & {s for sc in test for s in sc.seeds}
    dev_kw = {json.dumps([sc.env_id, sc.env_kwargs], sort_keys=True) for sc in dev}
    same = [
        sc.name for sc in test if json.dumps([sc.env_id, sc.env_kwargs], sort_keys=True) in dev_kw
    ]
    assert sorted(same) == ["parking", "parking_obstacles", "pymunk_parking"]


def test_committed_test_split_is_the_generated_one():
    spec = importlib.util.spec_from_file_location(
        "make_test_split", ROOT / "benchmarks" / "make_test_split.py"
    )
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    assert mod.OUT.read_text(encoding="utf-8") == mod.render(mod.build_rows())


def test_bench_on_the_test_split_records_it(tmp_path, capsys):
    """``nh-envs bench --suite test`` runs; run.json records the split, the protocol's files are
    written (one n/a-only cell keeps it cheap: kinematic_pvt cannot park)."""
    from nh_envs.bench.cli import main

    out = tmp_path / "res"
    rc = main(
        [
            "bench",
            "--suite",
            "test",
            "--scenarios",
            "parking",
            "--policies",
            "kinematic_pvt",
            "--no-plots",
            "--n-jobs",
            "1",
            "--out",
            str(out),
        ]
    )
    assert rc == 0
    run = json.loads((out / "run.json").read_text())
    assert run["split"] == "test" and run["resolution_m"] == pytest.approx(1e-4)
    assert run["seeds"] == {"parking": [2000, 2001]}
    assert "parking" in run["score_reference_m"]  # the zero-torque reference ran
    assert (out / "aggregate.md").is_file() and (out / "aggregate.csv").is_file()
