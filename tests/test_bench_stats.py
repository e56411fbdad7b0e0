"""The interval estimates of nh_envs.bench.stats on synthetic data with known answers, checked
against rliable's formulas (scipy's trim_mean and Mann-Whitney U), and the protocol's ranks."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats as sps

from nh_envs.bench import protocol, stats


def test_iqm_of_a_known_sample():
    # 8 values: the middle 4 after cutting 2 from each end -> mean(2, 3, 4, 5) = 3.5
    assert stats.iqm([100.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, -50.0]) == pytest.approx(3.5)
    assert stats.iqm([1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0]) == pytest.approx(4.5)
    rng = np.random.default_rng(3)
    for n in (1, 2, 3, 5, 10, 37):
        x = rng.lognormal(size=n)
        assert stats.iqm(x) == pytest.approx(sps.trim_mean(x, 0.25), rel=1e-12)


def test_iqm_rows():
    x = np.arange(24.0).reshape(3, 8)
    assert np.allclose(stats.iqm(x, axis=1), [3.5, 11.5, 19.5])


def test_ci_coverage_on_a_simulated_distribution():
    """The 95 % interval of the IQM covers the true IQM of a normal population (its mean) in
    ≈ 95 % of repetitions. 400 repetitions: the binomial standard error of the coverage is
    sqrt(0.95 · 0.05 / 400) = 1.1 %; percentile intervals of n = 3 × 20 runs undercover by a
    few percent (Agarwal et al. 2021, App. A.1), so the band is [0.88, 0.99]."""
    rng = np.random.default_rng(0)
    reps, hits = 400, 0
    for r in range(reps):
        tasks = [rng.normal(loc=1.0, scale=0.3, size=20) for _ in range(3)]
        est = stats.iqm_estimate(tasks, n_boot=500, seed=r)
        hits += est.lo <= 1.0 <= est.hi
    assert 0.88 <= hits / reps <= 0.99


def test_probability_of_improvement_known_answers():
    rng = np.random.default_rng(1)
    x = [rng.normal(size=200) for _ in range(3)]
    # identical distributions (the same runs): exactly 0.5, ties counting a half
    assert stats.probability_of_improvement(x, x) == pytest.approx(0.5)
    # disjoint: 1 and 0
    y = [t + 100.0 for t in x]
    assert stats.probability_of_improvement(y, x) == 1.0
    assert stats.probability_of_improvement(x, y) == 0.0
    # independent draws of one distribution: the interval holds 0.5
    z = [rng.normal(size=200) for _ in range(3)]
    est = stats.poi_estimate(x, z, n_boot=500)
    assert est.lo < 0.5 < est.hi
    # rliable's formula: the mean over tasks of U / (n m)
    a = [rng.normal(size=7), rng.normal(size=11)]
    b = [rng.normal(0.5, size=5), rng.normal(-0.2, size=9)]
    u = [
        sps.mannwhitneyu(p, q, alternative="greater").statistic / (p.size * q.size)
        for p, q in zip(a, b)
    ]
    assert stats.probability_of_improvement(a, b) == pytest.approx(np.mean(u), rel=1e-12)


def test_performance_profile_and_stratified_bootstrap():
    tasks = [np.array([0.1, 0.2, 0.3, 0.4]), np.array([0.5, 0.6])]
    prof, lo, hi = stats.performance_profile(tasks, [0.0, 0.25, 0.55, 1.0], n_boot=200)
    assert np.allclose(prof, [1.0, (0.5 + 1.0) / 2, 0.5 / 2, 0.0])
    assert np.all(lo <= prof + 1e-12) and np.all(prof <= hi + 1e-12)
    # a task's runs are resampled within the task only: a constant task stays constant
    reps = stats.stratified_bootstrap([np.ones(5), np.full(5, 3.0)], np.mean, n_boot=100)
    assert np.allclose(reps, 2.0)
    with pytest.raises(ValueError, match="tasks"):
        stats.iqm_estimate([[]])


def test_score_rule():
    r, ref = protocol.RESOLUTION, 1.0
    assert protocol.score(ref, False, ref) == 0.0
    assert protocol.score(10 * ref, False, ref) == 0.0  # clipped
    assert protocol.score(r, False, ref) == 1.0
    assert protocol.score(r / 100, False, ref) == 1.0  # below the resolution: clipped
    assert protocol.score(1e-2, False, ref) == pytest.approx(0.5)  # halfway in decades
    assert protocol.score(1e-3, True, ref) == 0.0  # failed
    assert math.isnan(protocol.score(1e-3, False, math.nan))


def test_a_run_that_does_not_progress_fails():
    assert protocol.failed_run("failed", {"progress": 1.0})
    assert protocol.failed_run("ok", {"progress": protocol.MIN_PROGRESS - 1e-9})
    assert protocol.failed_run("ok", {"progress": math.nan})
    assert not protocol.failed_run("ok", {"progress": protocol.MIN_PROGRESS})
    assert not protocol.failed_run("ok", {})  # a result written before the metric


def test_the_weak_reference_of_a_path_row_is_its_lost_bound():
    from nh_envs.bench.reference import PATH_TASK, lost_bound, reference_errors
    from nh_envs.bench.suites import Scenario
    from nh_envs.evaluation import EpisodeResult

    path = Scenario("p", "nh_envs/PathFollowing-v0", seeds=(1,))
    track = Scenario("t", "nh_envs/Tracking-v0", seeds=(1,))
    assert lost_bound(path) == (PATH_TASK, 3.0)
    assert lost_bound(Scenario("q", "nh_envs/PathFollowing-v0", {"max_error": 2.0})) == (
        PATH_TASK,
        2.0,
    )
    eps = [
        EpisodeResult(sc, protocol.REFERENCE_POLICY, 1, "ok", {"rmse_pos_ss": 0.02})
        for sc in ("p", "t")
    ]
    assert reference_errors(eps, [path, track]) == {"p": 3.0, "t": 0.02}
    assert reference_errors(eps) == {"p": 0.02, "t": 0.02}  # without the scenarios: as run


def _cell(name, errors, failed=0):
    return protocol.Cell(name, tuple(errors), failed)


def test_a_tie_below_the_resolution_gives_equal_ranks():
    rng = np.random.default_rng(2)
    a = _cell("a", 2.30e-8 + 1e-10 * rng.random(10))
    b = _cell("b", 2.19e-8 + 1e-10 * rng.random(10))  # smaller, consistently, by nanometres
    c = _cell("c", 5e-3 + 1e-5 * rng.random(10))  # clearly worse
    ranks = protocol.rank_cells([a, b, c])
    assert ranks["a"] == ranks["b"] == 1.5 and ranks["c"] == 3.0
    assert not protocol.clearly_better(b, a) and protocol.clearly_better(a, c)


def test_overlapping_intervals_do_not_rank():
    rng = np.random.default_rng(4)
    a = _cell("a", rng.normal(5e-3, 2e-3, size=6).clip(1e-4))
    b = _cell("b", rng.normal(5.3e-3, 2e-3, size=6).clip(1e-4))  # gap > resolution, CIs overlap
    assert protocol.rank_cells([a, b]) == {"a": 1.5, "b": 1.5}
    # separated, above the resolution: ranked; fewer failures rank first
    d = _cell("d", [1e-3] * 4)
    e = _cell("e", [3e-3] * 4)
    assert protocol.rank_cells([d, e]) == {"d": 1.0, "e": 2.0}
    assert protocol.rank_cells([_cell("d", [1e-3] * 4, 1), e]) == {"d": 2.0, "e": 1.0}


def test_aggregates_of_a_synthetic_bench():
    """Scores, group IQMs and P(improvement) from episodes with known errors: a learned policy
    at 1 mm everywhere against a classical one at 10 mm (reference 1 m, resolution 0.1 mm)."""
    from dataclasses import dataclass

    from nh_envs.bench.aggregates import BEST_CLASSICAL, compute
    from nh_envs.bench.leaderboard import BenchResult, aggregate
    from nh_envs.bench.suites import Scenario
    from nh_envs.evaluation import EpisodeResult
    from nh_envs.evaluation import metrics as M

    @dataclass(frozen=True)
    class P:
        name: str
        kind: str

    def ep(sc, pol, seed, err, ts=None):
        m = {k: 0.0 for k in M.METRICS} | {"progress": 1.0}
        m["rmse_pos_ss"] = err
        return EpisodeResult(sc, pol, seed, "ok", m, training_seed=ts)

    scs = [
        Scenario("a", "nh_envs/Tracking-v0", seeds=(1, 2), group="slip"),
        Scenario("b", "nh_envs/Tracking-v0", seeds=(1, 2), group="payload"),
    ]
    eps = [
        ep(s.name, pol, k, err * (1 + 0.01 * k), ts)
        for s in scs
        for pol, err, tss in (("agent", 1e-3, (0, 1, 2)), ("law", 1e-2, (None,)))
        for ts in tss
        for k in s.seeds
    ]
    pols = [P("law", "baseline"), P("agent", "agent")]
    res = BenchResult(
        "x", scs, pols, eps, aggregate(eps, scs, ["law", "agent"]), 0.0, [], {"a": 1.0, "b": 1.0}
    )
    agg = compute(res, n_boot=200)
    assert agg.learned == ["agent"] and agg.classical == ["law"]
    assert agg.scores[("a", "agent")].size == 6  # 3 training seeds x 2 episodes
    assert agg.iqm[("perturbed", "agent")][0].value == pytest.approx(0.75, abs=0.01)
    assert agg.iqm[("perturbed", "law")][0].value == pytest.approx(0.5, abs=0.01)
    assert agg.poi[("perturbed", "agent", "law")][0].as_tuple() == (1.0, 1.0, 1.0)
    assert agg.poi[("slip", "agent", BEST_CLASSICAL)][0].value == 1.0
    ranks = {e.scenario + e.policy: e.rank for e in res.entries}
    assert ranks["aagent"] == 1.0 and ranks["alaw"] == 2.0
