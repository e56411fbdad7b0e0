"""nh_envs.evaluation.metrics on hand-made series with known answers; nh_envs.evaluation
(determinism, serial == parallel, failures kept, not applicable, the wrap_env hook, errors),
by name through nh_envs.bench.evaluate; the core's refusal of names; plots from series."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import nh_envs  # noqa: F401  (registers the ids)
from nh_envs import evaluation
from nh_envs.bench import evaluate  # the core's evaluate, also by name
from nh_envs.bench.policies import resolve_policy
from nh_envs.env import MEASUREMENT_NAMES
from nh_envs.errors import NotApplicableError
from nh_envs.evaluation import SERIES_KEYS
from nh_envs.evaluation import metrics as M

SHORT = {"duration": 2.0}


# -- metrics: hand-made series with known answers ---------------------------------------------
def test_rms_and_position_metrics_known_answers():
    assert M.rmse_pos([3.0, 4.0]) == pytest.approx(math.sqrt(12.5))
    t = np.linspace(0.0, 1.0, 101)
    e = np.where(t < 0.75 - 1e-9, 1.0, 0.5)
    assert M.rmse_pos_ss(t, e) == pytest.approx(0.5)
    assert M.rmse_pos(e) == pytest.approx(math.sqrt((75 * 1.0 + 26 * 0.25) / 101))
    spike = np.full_like(t, 0.1)
    spike[5] = 9.0  # in the first 20 %: ignored by max_pos
    spike[50] = 0.3
    assert M.max_pos(t, spike) == pytest.approx(0.3)
    # the windows are relative to the episode's own length (a failed, short episode)
    assert M.rmse_pos_ss(t[:41], e[:41]) == pytest.approx(1.0)


def test_heading_velocity_and_torque_metrics_known_answers():
    assert M.rmse_heading([2 * math.pi + 0.1, -0.1]) == pytest.approx(0.1)
    vel = np.array([[4.0, 5.0], [4.0, 5.0]])
    ref = np.array([[1.0, 1.0], [1.0, 1.0]])
    assert M.rmse_vel(vel, ref) == pytest.approx(5.0)
    assert M.effort(np.tile([1.0, 2.0], (10, 1))) == pytest.approx(5.0)
    tau = np.array([[2.0, 0.0], [0.0, -2.0], [1.0, 1.0], [0.0, 0.0]])
    assert M.saturation(tau, 2.0) == pytest.approx(0.5)
    alt = np.array([[1.0, 0.0], [-1.0, 0.0]] * 5)
    assert M.torque_rate(alt) == pytest.approx(2.0)
    assert M.torque_rate(np.ones((7, 2))) == 0.0
    assert M.peak_slip([0.01, -0.03, 0.02]) == pytest.approx(0.03)


def test_success_thresholds():
    assert M.success(0.049, 0.099)
    assert not M.success(0.051, 0.0)
    assert not M.success(0.0, 0.11)
    assert M.success(0.0, 2 * math.pi + 0.05)  # wrapped
    assert not M.success(0.0, 0.0, failed=True)


def test_progress_is_the_driven_over_the_asked_distance():
    ref = np.column_stack([np.full(11, 0.5), np.zeros(11)])
    half = np.column_stack([np.r_[9.0, np.full(10, 0.25)], np.zeros(11)])  # sample 0 unused
    assert M.progress(half, ref) == pytest.approx(0.5)
    assert M.progress(ref, ref) == pytest.approx(1.0)
    assert M.progress(np.zeros((11, 2)), ref) == 0.0  # stayed at the start
    assert M.progress(np.zeros((11, 2)), np.zeros((11, 2))) == 1.0  # nothing asked (parking)


def test_episode_metrics_reads_every_key_and_skips_torque_row_0():
    n = 11
    series = {
        "time": np.linspace(0, 1, n),
        "pos_err": np.full(n, 0.02),
        "heading_err": np.full(n, 0.05),
        "velocity": np.zeros((n, 2)),
        "ref_velocity": np.zeros((n, 2)),
        "torque": np.vstack([[100.0, 100.0], np.tile([3.0, 4.0], (n - 1, 1))]),
        "slip": np.zeros((n, 3)),
    }
    m = M.episode_metrics(series, torque_limit=4.0, failed=False, step_cost_us=12.0)
    assert set(m) == set(M.METRICS)
    assert m["effort"] == pytest.approx(25.0)
    assert m["saturation"] == pytest.approx(1.0)
    assert m["torque_rate"] == 0.0
    assert m["success"] == 1.0 and m["failed"] == 0.0 and m["step_cost_us"] == 12.0


def test_bootstrap_interval():
    mean, lo, hi = M.bootstrap_ci([2.0, 2.0, 2.0])
    assert (mean, lo, hi) == (2.0, 2.0, 2.0)
    vals = np.random.default_rng(0).normal(1.0, 0.1, 40)
    a = M.bootstrap_ci(vals)
    assert a == M.bootstrap_ci(vals)  # seeded
    assert a[1] < a[0] < a[2] and a[0] == pytest.approx(vals.mean())
    assert a[1] < 1.0 < a[2]
    assert all(math.isnan(v) for v in M.bootstrap_ci([]))
    assert M.bootstrap_ci([1.0, math.nan, 3.0])[0] == pytest.approx(2.0)


# -- policies for the harness tests (generic objects with SB3's predict) -------------------------
class ConstantPolicy:
    """A fixed action, on the task observation."""

    observation_mode = "task"

    def __init__(self, action=(0.3, 0.2), tasks=None):
        self.action = np.asarray(action, dtype=np.float32)
        if tasks is not None:
            self.tasks = tasks
        self.seen_dims: list[int] = []

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        obs = np.asarray(observation)
        self.seen_dims.append(obs.shape[-1])
        return np.tile(self.action, (obs.shape[0], 1)), state


class MeasurementPolicy(ConstantPolicy):
    observation_mode = "measurement"

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        obs = np.asarray(observation)
        if obs.shape[-1] != len(MEASUREMENT_NAMES):
            raise AssertionError(f"got a {obs.shape[-1]}-dim observation, not the measurement")
        return super().predict(observation, state, episode_start, deterministic)


class _Flip(gym.ActionWrapper):
    def action(self, action):
        return -np.asarray(action)


class WrappingPolicy(ConstantPolicy):
    """Declares wrap_env: the evaluator must apply it (a generic hook)."""

    def wrap_env(self, env):
        return _Flip(env)


def _metrics_wo_cost(res):
    return [{k: v for k, v in m.items() if k != "step_cost_us"} for m in res.metrics()]


def test_evaluate_series_and_metrics_of_an_object_policy():
    res = evaluate(ConstantPolicy(), "nh_envs/Tracking-v0", SHORT, episodes=2, seed=5)
    assert [e.seed for e in res.episodes] == [5, 6]
    ep = res.episodes[0]
    assert ep.status == "ok" and ep.steps == 100
    assert set(ep.series) == set(SERIES_KEYS)
    s = ep.series
    assert s["time"].shape == (101,) and s["time"][0] == 0.0
    assert s["time"][-1] == pytest.approx(2.0)
    assert s["pose"].shape == (101, 3) and s["torque"].shape == (101, 2)
    lim = gym.make("nh_envs/Tracking-v0").unwrapped.true_robot.torque_limit
    np.testing.assert_allclose(
        s["torque"][1:], np.tile([0.3 * lim, 0.2 * lim], (100, 1)), rtol=1e-6
    )
    assert set(ep.metrics) == set(M.METRICS)
    assert ep.metrics["effort"] == pytest.approx((0.3**2 + 0.2**2) * lim**2, rel=1e-5)
    assert ep.metrics["torque_rate"] == pytest.approx(0.0, abs=1e-9)
    assert ep.metrics["step_cost_us"] > 0
    assert np.all(np.isfinite(list(ep.metrics.values())))
    # the series reproduce the metrics
    assert ep.metrics["rmse_pos"] == pytest.approx(M.rmse_pos(s["pos_err"]))


def test_evaluate_builds_the_env_in_the_declared_observation_mode():
    pol = ConstantPolicy()
    res = evaluate(MeasurementPolicy(), "nh_envs/Tracking-v0", SHORT, episodes=1)
    assert res.episodes[0].status == "ok"
    evaluate(pol, "nh_envs/Tracking-v0", SHORT, episodes=1)
    task_dim = gym.make("nh_envs/Tracking-v0").observation_space.shape[0]
    spec = resolve_policy(pol)
    assert spec.observation_mode == "task" and task_dim != len(MEASUREMENT_NAMES)


def test_deterministic_for_a_seed():
    kw = {
        **SHORT,
        "noise": {"pose": 0.01},
        "disturbance": {"kind": "noise", "amplitude": [1.0, 0.2]},
    }
    a = evaluate("backstepping", "nh_envs/Tracking-v0", kw, episodes=2, seed=11)
    b = evaluate("backstepping", "nh_envs/Tracking-v0", kw, episodes=2, seed=11)
    c = evaluate("backstepping", "nh_envs/Tracking-v0", kw, episodes=2, seed=12)
    assert _metrics_wo_cost(a) == _metrics_wo_cost(b)
    assert _metrics_wo_cost(a) != _metrics_wo_cost(c)
    for ea, eb in zip(a.episodes, b.episodes):
        for k in SERIES_KEYS:
            np.testing.assert_array_equal(ea.series[k], eb.series[k])
    # a second episode of the same policy object starts from a fresh copy
    pol = ConstantPolicy()
    r = evaluate(pol, "nh_envs/Tracking-v0", SHORT, episodes=1, seed=3)
    assert pol.seen_dims == []  # the caller's object is never mutated
    assert r.episodes[0].status == "ok"


def test_serial_equals_parallel():
    kw = {**SHORT, "disturbance": {"kind": "noise", "amplitude": [1.0, 0.2]}}
    serial = evaluate("nn_backstepping", "nh_envs/Tracking-v0", kw, episodes=3, seed=21)
    par = evaluate("nn_backstepping", "nh_envs/Tracking-v0", kw, episodes=3, seed=21, n_jobs=2)
    assert [e.seed for e in par.episodes] == [21, 22, 23]
    assert _metrics_wo_cost(serial) == _metrics_wo_cost(par)
    for es, ep in zip(serial.episodes, par.episodes):
        for k in SERIES_KEYS:
            np.testing.assert_array_equal(es.series[k], ep.series[k])


def test_an_early_termination_counts_as_failed_with_metrics_kept():
    # full forward torque leaves a slow circle: lost at max_error
    res = evaluate(
        ConstantPolicy((1.0, 1.0)),
        "nh_envs/Tracking-v0",
        {"duration": 10.0, "max_error": 0.3, "reference": "circle", "speed": 0.2},
        episodes=2,
        seed=0,
    )
    for ep in res.episodes:
        assert ep.status == "failed"
        assert ep.steps < 500
        assert ep.metrics["failed"] == 1.0 and ep.metrics["success"] == 0.0
        assert math.isfinite(ep.metrics["rmse_pos"]) and ep.metrics["max_pos"] > 0.3
        assert "lost the reference" in ep.reason
    assert len(res.metrics()) == 2  # kept, never dropped
    assert res.summary()["failed"][0] == 1.0


def test_not_applicable_is_reported_not_raised():
    res = evaluate("backstepping", "nh_envs/Parking-v0", SHORT, episodes=2)
    assert not res.applicable
    assert {e.status for e in res.episodes} == {"not_applicable"}
    assert "parking" in res.episodes[0].reason
    res = evaluate(ConstantPolicy(tasks=("parking",)), "nh_envs/Tracking-v0", SHORT, episodes=1)
    assert res.episodes[0].status == "not_applicable"

    class Refuses(ConstantPolicy):
        def wrap_env(self, env):
            raise NotApplicableError("needs the flexible plant")

    # a not-applicable error from wrap_env is a crash of the policy's wrapper, not hidden:
    with pytest.raises(NotApplicableError):
        evaluate(Refuses(), "nh_envs/Tracking-v0", SHORT, episodes=1)
    rec = evaluate(Refuses(), "nh_envs/Tracking-v0", SHORT, episodes=1, errors="record")
    assert rec.episodes[0].status == "error" and "flexible" in rec.episodes[0].reason


def test_wrap_env_hook_is_applied():
    plain = evaluate(ConstantPolicy(), "nh_envs/Tracking-v0", SHORT, episodes=1, seed=1)
    flipped = evaluate(WrappingPolicy(), "nh_envs/Tracking-v0", SHORT, episodes=1, seed=1)
    np.testing.assert_allclose(
        flipped.episodes[0].series["torque"][1:], -plain.episodes[0].series["torque"][1:]
    )


def test_clear_errors_on_bad_input():
    with pytest.raises(ValueError, match="unknown env id 'nh_envs/Nope-v0'.*Tracking"):
        evaluate(ConstantPolicy(), "nh_envs/Nope-v0")
    with pytest.raises(TypeError, match="not_a_kwarg"):
        evaluate(ConstantPolicy(), "nh_envs/Tracking-v0", {"not_a_kwarg": 1})
    with pytest.raises(ValueError, match="observation"):
        evaluate("backstepping", "nh_envs/Tracking-v0", {"observation": "task"})
    with pytest.raises(ValueError, match="episodes"):
        evaluate(ConstantPolicy(), "nh_envs/Tracking-v0", episodes=0)
    with pytest.raises(ValueError, match="n_jobs"):
        evaluate(ConstantPolicy(), "nh_envs/Tracking-v0", SHORT, n_jobs=0)
    with pytest.raises(TypeError, match="predict"):
        evaluate(object(), "nh_envs/Tracking-v0")
    with pytest.raises(ValueError, match="unknown policy 'no_such_policy'.*backstepping"):
        evaluate("no_such_policy", "nh_envs/Tracking-v0")

    class BadMode(ConstantPolicy):
        observation_mode = "pixels"

    with pytest.raises(ValueError, match="observation_mode"):
        evaluate(BadMode(), "nh_envs/Tracking-v0")


# -- the core runs factories and predict objects; names belong to the bench layer -------------
def test_the_core_refuses_names_and_runs_factories():
    from baselines.plugin import BaselineFactory

    with pytest.raises(TypeError, match=r"nh_envs\.bench\.evaluate"):
        evaluation.evaluate("backstepping", "nh_envs/Tracking-v0", SHORT, episodes=1)
    core = evaluation.evaluate(
        BaselineFactory("backstepping"), "nh_envs/Tracking-v0", SHORT, episodes=2, seed=3
    )
    named = evaluate("backstepping", "nh_envs/Tracking-v0", SHORT, episodes=2, seed=3)
    assert core.policy == named.policy == "backstepping"
    assert _metrics_wo_cost(core) == _metrics_wo_cost(named)


class _Factory:
    """A policy factory of the protocol: a fresh ConstantPolicy per episode."""

    name = "const_factory"
    observation_mode = "task"
    tasks = ("tracking",)

    def __init__(self):
        self.built = 0

    def build(self, env):
        self.built += 1
        return ConstantPolicy()


def test_a_factory_builds_one_policy_per_episode_and_declares_its_tasks():
    f = _Factory()
    res = evaluation.evaluate(f, "nh_envs/Tracking-v0", SHORT, episodes=2)
    assert f.built == 2 and res.policy == "const_factory"
    assert [e.status for e in res.episodes] == ["ok", "ok"]
    na = evaluation.evaluate(f, "nh_envs/Parking-v0", SHORT, episodes=1)
    assert na.episodes[0].status == "not_applicable" and f.built == 2


def test_a_baseline_not_applicable_error_is_the_core_one():
    from baselines.base import NotApplicableError as BaselineNotApplicable

    assert issubclass(BaselineNotApplicable, NotApplicableError)
    assert issubclass(NotApplicableError, ValueError)


def test_the_core_imports_no_upper_layer():
    import subprocess
    import sys

    code = (
        "import sys, nh_envs, nh_envs.evaluation; "
        "print([m for m in sys.modules if m.split('.')[0] in "
        "('baselines', 'agents', 'torch', 'stable_baselines3') or m.startswith('nh_envs.bench')])"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


class NaNAfter(ConstantPolicy):
    """Diverges after a few steps (a NaN action): the episode fails, it does not crash."""

    def __init__(self):
        super().__init__()
        self.k = 0

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        self.k += 1
        action, state = super().predict(observation, state, episode_start, deterministic)
        return (action * np.nan if self.k > 10 else action), state


def test_a_non_finite_action_fails_the_episode():
    (ep,) = evaluate(NaNAfter(), "nh_envs/Tracking-v0", SHORT, episodes=1).episodes
    assert ep.status == "failed" and ep.steps == 10 and "non-finite" in ep.reason
    assert ep.metrics["failed"] == 1.0 and math.isfinite(ep.metrics["rmse_pos"])


def test_plots_from_series(tmp_path, monkeypatch):
    from nh_envs.bench import plots

    res = evaluate(ConstantPolicy(), "nh_envs/Tracking-v0", SHORT, episodes=1)
    series = {"const": res.episodes[0].series}
    for fn in (plots.plot_trajectories, plots.plot_errors, plots.plot_torques):
        path = fn("demo", series, str(tmp_path / f"{fn.__name__}.png"))
        assert (tmp_path / f"{fn.__name__}.png").stat().st_size > 1000, path
    import sys

    monkeypatch.setitem(sys.modules, "matplotlib.figure", None)
    with pytest.raises(ImportError, match=r"pip install 'nh-envs\[plots\]'"):
        plots.plot_errors("demo", series, str(tmp_path / "x.png"))


def test_harness_imports_no_torch_matplotlib_or_pygame():
    import subprocess
    import sys

    code = (
        "import sys, nh_envs.evaluation, nh_envs.bench.leaderboard, nh_envs.bench.cli, "
        "nh_envs.bench.suites; "
        "print([m for m in ('torch', 'stable_baselines3', 'matplotlib', 'pygame', 'pymunk') "
        "if m in sys.modules])"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
