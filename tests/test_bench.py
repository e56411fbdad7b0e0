"""The bench layer's suites (the default suite covers docs/benchmarks.md, files, errors) and
the leaderboard's aggregation and ranking."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import nh_envs  # noqa: F401  (registers the ids)
from nh_envs.bench.leaderboard import aggregate, summary
from nh_envs.bench.suites import Scenario, get_suite, load_suite, validate_suite
from nh_envs.evaluation import EVAL_SEED_BASE, EpisodeResult
from nh_envs.evaluation import metrics as M


# -- suites ------------------------------------------------------------------------------------
def test_default_suite_covers_benchmarks_md():
    rows = get_suite("default")
    groups = {sc.group for sc in rows}
    assert {
        "paper",
        "reference",
        "slip",
        "payload",
        "geometry",
        "disturbance",
        "noise",
        "path",
        "parking",
    } <= groups
    paper_ids = {sc.env_id for sc in rows if sc.group == "paper"}
    assert {
        "nh_envs/DongXu2001-v0",
        "nh_envs/FierroLewis1997Line-v0",
        "nh_envs/FierroLewis1997Vertical-v0",
        "nh_envs/FierroLewis1997Parking-v0",
        "nh_envs/Lang2013EKF-v0",
        "nh_envs/SlipLemniscate2021-v0",
    } <= paper_ids
    refs = {sc.env_kwargs.get("reference") for sc in rows if sc.group == "reference"}
    assert {"circle", "lemniscate", "figure_eight", "random_spline"} <= refs
    slip = [
        (sc.env_kwargs["epsilon"], sc.env_kwargs.get("grip")) for sc in rows if sc.group == "slip"
    ]
    for eps in (1e-4, 1e-3, 1e-2):
        assert (eps, None) in slip and any(e == eps and g is not None for e, g in slip)
    payload = [sc for sc in rows if sc.group == "payload"]
    assert all(sc.env_kwargs["mismatch"] == {"mass": 1.5, "inertia": 1.5} for sc in payload)
    geo = [sc.env_kwargs["mismatch"] for sc in rows if sc.group == "geometry"]
    assert all(abs(v - 1.0) == pytest.approx(0.1) for g in geo for v in g.values())
    # held-out evaluation seeds (training/tuning seeds are below EVAL_SEED_BASE)
    assert all(s >= EVAL_SEED_BASE for sc in rows for s in sc.seeds)
    assert all(
        sc.env_kwargs["seed"] >= 9000
        for sc in rows
        if sc.env_kwargs.get("reference") == "random_spline"
    )
    smoke = get_suite("smoke")
    assert 0 < len(smoke) < len(rows)


def test_every_default_scenario_builds():
    validate_suite(get_suite("default"), check_envs=True)


def test_suite_files_and_errors(tmp_path):
    rows = [
        {
            "name": "a",
            "env_id": "nh_envs/Tracking-v0",
            "env_kwargs": {"duration": 1.0},
            "seeds": [1000, 1001],
        }
    ]
    p = tmp_path / "s.json"
    p.write_text(json.dumps(rows))
    (sc,) = load_suite(p)
    assert sc.seeds == (1000, 1001) and sc.env_kwargs == {"duration": 1.0}
    y = tmp_path / "s.yaml"
    y.write_text("scenarios:\n  - name: b\n    env_id: nh_envs/Parking-v0\n    seeds: [1000]\n")
    assert get_suite(str(y))[0].name == "b"
    with pytest.raises(ValueError, match="unknown suite 'nope'"):
        get_suite("nope")
    with pytest.raises(FileNotFoundError):
        get_suite(str(tmp_path / "missing.yaml"))
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps([{"name": "x", "env_id": "nh_envs/Tracking-v0", "sedes": [1]}]))
    with pytest.raises(ValueError, match="unknown field.*sedes"):
        get_suite(str(bad))
    with pytest.raises(ValueError, match="unknown env id"):
        validate_suite([Scenario("x", "nh_envs/Nope-v0")])
    with pytest.raises(TypeError, match="scenario 'x'.*bogus"):
        validate_suite([Scenario("x", "nh_envs/Tracking-v0", {"bogus": 1})], check_envs=True)
    with pytest.raises(ValueError, match="seeds repeat"):
        Scenario("x", "nh_envs/Tracking-v0", seeds=(1, 1))


# -- leaderboard aggregation and ranking -------------------------------------------------------
def _ep(sc, pol, seed, ss, status="ok"):
    m = {k: 0.0 for k in M.METRICS} | {"progress": 1.0}
    m["rmse_pos_ss"] = ss
    m["failed"] = float(status == "failed")
    return EpisodeResult(sc, pol, seed, status, m if status in ("ok", "failed") else {})


def test_ranking_failures_first_then_headline_with_ties():
    scs = [
        Scenario("s1", "nh_envs/Tracking-v0", seeds=(1, 2)),
        Scenario("s2", "nh_envs/Tracking-v0", seeds=(1, 2)),
    ]
    eps = [
        _ep("s1", "a", 1, 0.1),
        _ep("s1", "a", 2, 0.3),  # mean 0.2
        _ep("s1", "b", 1, 0.01),
        _ep("s1", "b", 2, 0.01, "failed"),  # small but failed once
        _ep("s1", "c", 1, 0.2),
        _ep("s1", "c", 2, 0.2),  # ties with a
        _ep("s2", "a", 1, 0.5),
        _ep("s2", "a", 2, 0.5),
        _ep("s2", "b", 1, 0.1),
        _ep("s2", "b", 2, 0.1),
        _ep("s2", "c", 1, 0.0, "not_applicable"),
        _ep("s2", "c", 2, 0.0, "not_applicable"),
    ]
    entries = aggregate(eps, scs, ["a", "b", "c"])
    rank = {(e.scenario, e.policy): e.rank for e in entries}
    assert rank[("s1", "a")] == 1.5 and rank[("s1", "c")] == 1.5 and rank[("s1", "b")] == 3.0
    assert rank[("s2", "b")] == 1.0 and rank[("s2", "a")] == 2.0
    assert math.isnan(rank[("s2", "c")])
    cell = {(e.scenario, e.policy): e for e in entries}
    assert cell[("s2", "c")].status == "n/a" and cell[("s1", "b")].failed == 1
    assert cell[("s1", "a")].stats["rmse_pos_ss"][0] == pytest.approx(0.2)
    summ = {r["policy"]: r for r in summary(entries, ["a", "b", "c"])}
    assert summ["a"]["mean_rank"] == pytest.approx(1.75)
    assert summ["b"]["mean_rank"] == pytest.approx(2.0) and summ["b"]["wins"] == 1
    assert summ["c"]["scenarios"] == 1 and summ["c"]["not_applicable"] == 1


def test_the_actuation_scenarios_build_and_every_baseline_runs_on_them():
    """The ``actuation`` group (what the papers' laws do not model) builds, and every baseline
    runs on it through SB3's evaluate_policy (2 s episodes)."""
    pytest.importorskip("stable_baselines3")
    import gymnasium as gym
    from stable_baselines3.common.evaluation import evaluate_policy

    from baselines import BASELINES, NotApplicableError, make_baseline
    from nh_envs.bench.suites import get_suite

    rows = [s for s in get_suite("default") if s.group == "actuation"]
    assert {s.name for s in rows} == {
        "actuation_delay",
        "actuation_torque_half",
        "actuation_payload2",
        "actuation_grip0.3_eps1e-2",
        "actuation_noise10",
    }
    ran = 0
    for sc in rows:
        kw = {**sc.env_kwargs, "duration": 2.0, "observation": "measurement"}
        env = gym.make(sc.env_id, **kw)
        for name in BASELINES:
            try:
                policy = make_baseline(name, env)
            except NotApplicableError:
                continue
            mean, _ = evaluate_policy(policy, env, n_eval_episodes=1, warn=False)
            assert np.isfinite(mean)
            ran += 1
        env.close()
    assert ran >= 5 * 6


def test_a_halved_true_torque_limit_saturates_the_plant_not_the_action():
    """``mismatch={"torque_limit": 0.5}``: the action stays a fraction of the nominal limit;
    the plant clips at the true (halved) one."""
    import gymnasium as gym

    env = gym.make("nh_envs/Tracking-v0", mismatch={"torque_limit": 0.5})
    base = env.unwrapped
    env.reset(seed=0)
    lim = base.nominal_robot.torque_limit
    assert base.true_robot.torque_limit == 0.5 * lim
    _, _, _, _, info = env.step(np.array([0.25, -1.0], dtype=np.float32))
    assert info["measurement"]["torque"] == (0.25 * lim, -0.5 * lim)
