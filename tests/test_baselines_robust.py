"""Robustness of every registered baseline (``baselines/base.py``, "Robustness"), with numbers.

* an invalid measurement row (NaN, inf, 1e300) mid-episode: the row's action is the held one,
  its internal state is unchanged, one warning per episode, and the controller tracks afterwards
  as well as in a clean run;
* extreme-but-finite and non-finite inputs never raise and never put a non-finite number in a
  controller's state; a diverged law commands zero torque and keeps its state;
* an env that is not an nh-envs env is refused at construction with ``NotApplicableError``;
* every gain of every baseline: valid values accepted, invalid ones refused naming the field
  (a Hypothesis property; the number of inputs tried is printed, ``pytest -s`` shows it);
* ``nn_backstepping``'s weights stay finite and inside the projection ball on a low-grip
  flexible lemniscate, and the ball never binds in the paper experiments.
"""

from __future__ import annotations

import collections
import copy
import dataclasses
import math
import warnings
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import baselines
import nh_envs  # noqa: F401  (registers the ids)
from baselines.base import BASELINES, Baseline, NotApplicableError
from baselines.nn_backstepping import NNGains, project_weights
from nh_envs.dynamics.flexible.model import EPSILON_RANGE

hyp = pytest.importorskip("hypothesis")
st = pytest.importorskip("hypothesis.strategies")
given, settings, HealthCheck = hyp.given, hyp.settings, hyp.HealthCheck
sb3_vec = pytest.importorskip("stable_baselines3.common.vec_env")

# the gains dataclasses of the papers' laws; a `<law>_tuned` shares its law's (swept once), and
# NMPCGains' options are checked in tests/test_nmpc.py (test_bad_options_name_the_option)
NAMES = sorted(n for n in BASELINES if not n.endswith("_tuned") and not n.startswith("nmpc"))

#: one short episode per task (a robot every baseline of that task can drive)
TASK_ENVS: dict[str, tuple[str, dict[str, Any]]] = {
    "tracking": ("nh_envs/Tracking-v0", {"robot": "fierro_lewis", "duration": 10.0}),
    "parking": ("nh_envs/FierroLewis1997Parking-v0", {"duration": 15.0}),
    "path_following": ("nh_envs/PathFollowing-v0", {"duration": 10.0}),
}

#: the glitched steps (t = 2 s and 2.1 s): both inside one episode, so one warning
GLITCH_STEPS = (100, 105)


def make_env(name: str) -> gym.Env:
    env_id, kw = TASK_ENVS[BASELINES[name].tasks[0]]
    return gym.make(env_id, observation="measurement", **kw)


def glitch(obs: np.ndarray, kind: str) -> np.ndarray:
    """The measurement ``obs`` corrupted: one NaN entry, a row of +inf, or a row of 1e300."""
    o = np.array(obs, dtype=float)
    if kind == "nan":
        o[1] = np.nan  # x, read by every law (path following: through path_d's neighbours)
        o[-1] = np.nan
    elif kind == "inf":
        o[:] = np.inf
    else:
        o[:] = 1e300
    return o


def snapshot(policy: Baseline) -> dict[str, np.ndarray]:
    return copy.deepcopy(policy._state or {})


def assert_same_state(a: dict[str, np.ndarray], b: dict[str, np.ndarray]) -> None:
    assert a.keys() == b.keys()
    for k in a:
        np.testing.assert_array_equal(a[k], b[k], err_msg=k)  # NaN == NaN here (a sentinel)


def episode(name: str, kind: str | None) -> dict[str, Any]:
    """One seeded episode of ``name``; ``kind``: the glitch at :data:`GLITCH_STEPS` (None: clean).

    At each glitched step it checks the hold (action = the previous one, state unchanged)."""
    env = make_env(name)
    policy = baselines.make_baseline(name, env)
    obs, _ = env.reset(seed=0)
    err, prev, done, k = [], None, False, 0
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        while not done:
            if kind is not None and k in GLITCH_STEPS:
                before = snapshot(policy)
                action = policy.predict(glitch(obs, kind))[0]
                assert np.all(np.isfinite(action))
                np.testing.assert_array_equal(action, prev)  # held, bit for bit
                assert_same_state(snapshot(policy), before)
            else:
                action = policy.predict(obs)[0]
            prev = action
            obs, _, term, trunc, info = env.step(action)
            assert not term, f"{name} terminated at step {k}"
            err.append(info["position_error"])
            done, k = trunc, k + 1
    return {
        "err": np.array(err),
        "warnings": [str(w.message) for w in caught if issubclass(w.category, RuntimeWarning)],
        "held": int(policy.held_steps[0]),
        "diverged": bool(policy.diverged[0]),
    }


@pytest.fixture(scope="module")
def clean_runs() -> dict[str, dict[str, Any]]:
    return {}


def _clean(cache: dict[str, dict[str, Any]], name: str) -> dict[str, Any]:
    if name not in cache:
        cache[name] = episode(name, None)
    return cache[name]


@pytest.mark.parametrize("kind", ["nan", "inf", "1e300"])
@pytest.mark.parametrize("name", NAMES)
def test_invalid_measurement_is_held_and_tracking_recovers(name, kind, clean_runs):
    """NaN / inf / 1e300 in the measurement at 2 s and 2.1 s: the action is the held one and the
    state unchanged (checked in :func:`episode`), one RuntimeWarning, and the worst position
    error of the last fifth of the episode within 25 % (+ 1 mm) of the clean run's. Measured
    (m, clean → glitched): backstepping 6.106e-3 → 6.105e-3, dong_xu_adaptive 5.432e-3 →
    5.435e-3, ekf_kanayama 6.184e-3 → 6.181e-3, fierro_stabilization 1.70e-2 → 0.98e-2,
    kinematic_pi 6.184e-3 → 6.181e-3, kinematic_pvt 0.2352 → 0.2351, nn_backstepping 9.50e-3
    → 9.45e-3, slip_frenet 0.1121 → 0.1121 (the same for the three kinds)."""
    clean = _clean(clean_runs, name)
    run = episode(name, kind)
    assert run["held"] == len(GLITCH_STEPS)
    assert len(run["warnings"]) == 1 and "holding" in run["warnings"][0], run["warnings"]
    assert not run["diverged"] and not clean["diverged"]
    assert clean["warnings"] == []
    k0 = GLITCH_STEPS[0]
    np.testing.assert_array_equal(run["err"][:k0], clean["err"][:k0])  # same run before
    tail = len(clean["err"]) // 5
    worst_clean, worst = clean["err"][-tail:].max(), run["err"][-tail:].max()
    assert np.isfinite(worst)
    assert worst <= 1.25 * worst_clean + 1e-3, (worst, worst_clean)


def _recorded(name: str, n_steps: int = 30) -> list[np.ndarray]:
    """Batched (2-env) measurements of a short open-loop run."""
    env_id, kw = TASK_ENVS[BASELINES[name].tasks[0]]
    venv = sb3_vec.DummyVecEnv([lambda: gym.make(env_id, observation="measurement", **kw)] * 2)
    venv.seed(3)
    obs = [venv.reset()]
    for k in range(n_steps):
        a = np.array([[2e-3, 1e-3], [1e-3, -2e-3]], dtype=np.float32) * (1 + k % 3)
        obs.append(venv.step(a)[0])
    return obs


@pytest.mark.parametrize("name", NAMES)
def test_a_held_row_leaves_the_other_rows_alone(name):
    """In a batch, the glitched row is held with its state; the other row runs as in a clean
    twin (its action and state), and a new episode on the held row re-arms the warning."""
    obs = _recorded(name)
    probe = make_env(name)
    clean, hit = (baselines.make_baseline(name, probe) for _ in range(2))
    for o in obs[:20]:
        clean.predict(o)
        a_hit = hit.predict(o)[0]
    bad = np.array(obs[20], dtype=float)
    bad[0, 1] = np.nan
    before = snapshot(hit)
    with pytest.warns(RuntimeWarning, match=r"row\(s\) \[0\].*holding"):
        a_bad = hit.predict(bad)[0]
    a_ref = clean.predict(obs[20])[0]
    np.testing.assert_array_equal(a_bad[0], a_hit[0])  # row 0: its previous action
    np.testing.assert_allclose(a_bad[1], a_ref[1], rtol=1e-6, atol=1e-7)  # row 1: as clean
    after, ref = snapshot(hit), snapshot(clean)
    for k in after:
        np.testing.assert_array_equal(after[k][0], before[k][0], err_msg=k)
        np.testing.assert_allclose(after[k][1], ref[k][1], rtol=1e-6, atol=1e-9, err_msg=k)
    assert hit.held_steps.tolist() == [1, 0]
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the same episode: no second warning
        hit.predict(bad)
    with pytest.warns(RuntimeWarning, match="holding"):  # a new episode on row 0 warns again
        a_new = hit.predict(bad, episode_start=np.array([True, False]))[0]
    np.testing.assert_array_equal(a_new[0], [0.0, 0.0])  # zero before the first valid one
    assert hit.held_steps.tolist() == [1, 0]


@pytest.mark.parametrize("name", NAMES)
def test_held_before_the_first_valid_measurement_is_zero(name):
    policy = baselines.make_baseline(name, make_env(name))
    d = len(policy.observation_names)
    with pytest.warns(RuntimeWarning, match="holding"):
        action = policy.predict(np.full(d, np.nan))[0]
    np.testing.assert_array_equal(action, [0.0, 0.0])
    assert_same_state(snapshot(policy), policy.initial_state(1))


#: entries of an extreme measurement: finite (the law runs on them) or not (the row is held)
_FINITE = st.one_of(
    st.floats(-1e9, 1e9, allow_nan=False),
    st.sampled_from([0.0, 5e-324, -1e-300, 1e9, -1e9, 1.5707963267948966]),
)
_EXTREME = st.one_of(_FINITE, st.sampled_from([np.nan, np.inf, -np.inf, 1e300, -1e300, 1.7e308]))


@pytest.mark.parametrize("name", NAMES)
def test_extreme_measurements_never_raise_nor_enter_the_state(name):
    """Hypothesis: any mix of extreme entries in a measurement (one row or two) gives a finite
    action in [−1, 1] and a finite state, never an exception, also under
    ``np.seterr(all="raise")``. Counts of inputs tried are printed."""
    env = make_env(name)
    obs, _ = env.reset(seed=0)
    base = np.array(obs, dtype=float)
    tried: collections.Counter[str] = collections.Counter()

    @settings(max_examples=60, deadline=None, derandomize=True, database=None)
    @given(
        entries=st.one_of(
            st.dictionaries(st.integers(0, base.size - 1), _FINITE, min_size=1),
            st.dictionaries(st.integers(0, base.size - 1), _EXTREME, min_size=1),
        ),
        two_rows=st.booleans(),
    )
    def check(entries: dict[int, float], two_rows: bool) -> None:
        policy = baselines.make_baseline(name, env)
        policy.predict(np.stack([base, base]) if two_rows else base)  # a state to protect
        o = base.copy()
        for i, v in entries.items():
            o[i] = v
        batch = np.stack([o, base]) if two_rows else o
        with warnings.catch_warnings(), np.errstate(all="raise"):
            warnings.simplefilter("ignore", RuntimeWarning)  # the baseline's own reports
            action = policy.predict(batch)[0]
        assert np.all(np.isfinite(action)) and np.all(np.abs(action) <= 1.0)
        for k, v in (policy._state or {}).items():
            finite = np.isfinite(v)
            if k == "w_c":  # slip_frenet's "no previous command" sentinel is NaN
                finite |= np.isnan(v)
            assert finite.all(), k
        held = np.isnan(o).any() or np.abs(o).max() > policy.measurement_limit
        tried["held" if held else "run"] += 1

    check()
    print(f"{name}: {sum(tried.values())} extreme measurements tried ({dict(tried)})")
    assert tried["run"] > 0 and tried["held"] > 0


class _Diverging(Baseline):
    """A test law: NaN torque when x > 0, a math-module error when x < -1, else a ramp."""

    name = "diverging (test)"
    Gains = type(None)

    def initial_state(self, n: int) -> dict[str, np.ndarray]:
        return {"count": np.zeros(n)}

    def act(self, obs: np.ndarray, st_: dict[str, np.ndarray]) -> np.ndarray:
        x = obs[:, 0]
        st_["count"] = st_["count"] + np.where(x > 0, np.nan, 1.0)
        if obs.shape[0] == 1 and x[0] < -1:
            math.sqrt(-1.0)  # the scalar path's "math domain error"
        if obs.shape[0] == 1 and x[0] < -0.5:
            raise ValueError("a bug, not arithmetic")
        return np.column_stack([np.where(x > 0, np.nan, 0.1), np.full_like(x, 0.2)])


def _diverging() -> _Diverging:
    return _Diverging(observation_names=["x", "y"], dt=0.02, nominal="fierro_lewis")


def test_a_diverged_law_commands_zero_and_keeps_its_state():
    b = _diverging()
    limit = b.nominal.torque_limit
    b.predict(np.array([[0.0, 0.0], [0.0, 0.0]]))
    assert b._state["count"].tolist() == [1.0, 1.0]
    with pytest.warns(RuntimeWarning, match=r"row\(s\) \[0\] produced a non-finite"):
        action = b.predict(np.array([[1.0, 0.0], [0.0, 0.0]]))[0]
    np.testing.assert_array_equal(action[0], [0.0, 0.0])  # zero torque on the diverged row
    np.testing.assert_allclose(action[1], [0.1 / limit, 0.2 / limit], rtol=1e-6)
    assert b._state["count"].tolist() == [1.0, 2.0]  # the NaN never entered row 0's state
    assert b.diverged.tolist() == [True, False]
    single = _diverging()
    with pytest.warns(RuntimeWarning, match="non-finite"):  # the scalar path's math error
        np.testing.assert_array_equal(single.predict(np.array([-2.0, 0.0]))[0], [0.0, 0.0])
    assert single._state["count"].tolist() == [0.0]
    with pytest.raises(ValueError, match="a bug"):  # other errors are not hidden
        single.predict(np.array([-0.7, 0.0]))


# -- not an nh-envs env ---------------------------------------------------------------------
@pytest.mark.parametrize("env_id", ["CartPole-v1", "Pendulum-v1"])
@pytest.mark.parametrize("name", NAMES)
def test_a_non_nh_envs_env_is_not_applicable(name, env_id):
    with pytest.raises(NotApplicableError, match=rf"nh-envs envs only.*'{env_id}'"):
        baselines.make_baseline(name, gym.make(env_id))


def test_a_non_nh_envs_vec_env_is_not_applicable():
    venv = sb3_vec.DummyVecEnv([lambda: gym.make("CartPole-v1")])
    with pytest.raises(NotApplicableError, match="'CartPole-v1'"):
        baselines.make_baseline("backstepping", venv)
    vec = gym.vector.SyncVectorEnv([lambda: gym.make("CartPole-v1")])
    with pytest.raises(NotApplicableError, match="nh-envs envs only"):
        baselines.make_baseline("nn_backstepping", vec)


def test_construction_arguments_are_checked():
    env = make_env("backstepping")
    for kw, field in [
        ({"seed": "1"}, "seed"),
        ({"seed": 1.5}, "seed"),
        ({"oracle": "yes"}, "oracle"),
    ]:
        with pytest.raises((TypeError, ValueError), match=field):
            baselines.make_baseline("backstepping", env, **kw)
    with pytest.raises(ValueError, match="dt must be > 0"):
        BASELINES["backstepping"](nominal="fierro_lewis", observation_names=["x"], dt=0.0)


# -- gains: a property over every field of every baseline ------------------------------------
_POS = st.floats(1e-3, 1e3)
_NONNEG = st.one_of(st.just(0.0), _POS)


def _seqs(elem: Any, n: int) -> Any:
    """``n`` numbers as a tuple, a list or a numpy array."""
    t = st.tuples(*[elem] * n)
    return st.one_of(t, t.map(list), t.map(np.array))


#: generic refusals of a positive real gain: wrong types, non-finite, <= 0, wrong shapes
_NOT_POSITIVE = [None, True, False, 1 + 0j, "1.0", "x", b"1", {}, [1.0], (1.0, 2.0),
                 np.array([1.0]), np.nan, np.inf, -np.inf, -1.0, 0.0, -1e-3]  # fmt: skip


def _field_spec(gains: type, field: str) -> tuple[Any, list[Any]]:
    """(strategy of valid values, list of invalid values) of ``gains.field``."""
    cls = gains.__name__
    bad_pair = [None, "5", True, 1 + 0j, [1.0], [1.0, 2.0, 3.0], [1.0, -1.0], [0.0, 1.0],
                [1.0, np.nan], [True, 1.0], np.array([[1.0, 2.0], [3.0, 4.0]])]  # fmt: skip
    if field == "n_hidden":
        return st.integers(1, 20), [None, True, 1.0, 2.5, "3", 0, -1, 1 + 0j, np.nan]
    if field == "delta1":
        return st.floats(1e-3, 0.999), [*_NOT_POSITIVE, 1.0, 1.5]
    if field == "epsilon":  # the ε assumed by slip_frenet: 0 or in the flexible plant's range
        lo, hi = EPSILON_RANGE
        return st.one_of(st.just(0.0), st.floats(lo, hi)), [
            *[v for v in _NOT_POSITIVE if not (isinstance(v, float) and v == 0.0)],
            lo / 2, hi * 2, 1e-12, 1e300]  # fmt: skip
    if field in ("excitation_time", "sigma_wheel", "q_xy", "q_theta"):
        return _NONNEG, [v for v in _NOT_POSITIVE if not (isinstance(v, float) and v == 0.0)]
    if field == "excitation_speeds":  # any two real numbers
        return _seqs(st.floats(-10.0, 10.0), 2), [None, 1.0, "ab", True, 1 + 0j, [1.0],
            [1.0, 2.0, 3.0], [1.0, np.nan], [True, 1.0], [1.0, "a"]]  # fmt: skip
    if field == "sigma_pose":
        return _seqs(_POS, 3), [None, 0.1, "abc", [0.1, 0.1], [0.1, 0.1, 0.0], [0.1, 0.1, -1.0],
                                [0.1, 0.1, np.nan], [True, 0.1, 0.1], [0.1, 0.1, 0.1, 0.1]]  # fmt: skip
    if field == "variant":
        return st.sampled_from(["nn", "backstepping"]), [None, True, 1, "pid", "", b"nn"]
    if field == "g_function":
        return st.sampled_from(["quadratic", "switched"]), [None, 0, "cubic", "QUADRATIC"]
    if field == "projection":
        return st.booleans(), [None, 0, 1, "true", "False", 1.0, np.array([True])]
    if field == "weight_bound":  # >= z_m (20 by default); inf turns the projection off
        return st.one_of(st.floats(20.0, 1e6), st.just(math.inf)), [
            *[v for v in _NOT_POSITIVE if v is not np.inf], 10.0, 19.99]  # fmt: skip
    if field == "z_m":  # <= weight_bound (100 by default)
        return st.floats(1e-3, 100.0), [*_NOT_POSITIVE, 150.0]
    if cls == "DongXuGains" and field in ("kp", "gamma"):  # one number or two, each > 0
        return st.one_of(_POS, _seqs(_POS, 2)), bad_pair
    if cls == "DongXuGains" and field == "a0":  # None: the nominal inertias
        return st.one_of(st.none(), _POS, _seqs(_POS, 2)), bad_pair[1:]
    if field in ("kp", "ki"):  # wheel PI: None derives them from the nominal robot
        return st.one_of(st.none(), _POS), [v for v in _NOT_POSITIVE if v is not None]
    return _POS, _NOT_POSITIVE


_FIELDS = [(name, f.name) for name in NAMES for f in dataclasses.fields(BASELINES[name].Gains)]


def _gains_property(max_examples: int, derandomize: bool) -> None:
    envs = {name: make_env(name) for name in NAMES}
    tried: collections.Counter[str] = collections.Counter()

    @settings(
        max_examples=max_examples,
        deadline=None,
        derandomize=derandomize,
        database=None,
        suppress_health_check=[HealthCheck.too_slow],
    )
    @given(case=st.sampled_from(_FIELDS), valid=st.booleans(), data=st.data())
    def check(case: tuple[str, str], valid: bool, data: Any) -> None:
        name, field = case
        gains = BASELINES[name].Gains
        good, bad = _field_spec(gains, field)
        value = data.draw(good if valid else st.sampled_from(bad), label=field)
        if valid:
            g = baselines.make_baseline(name, envs[name], **{field: value}).gains
            assert isinstance(g, gains)
        else:
            with pytest.raises((TypeError, ValueError)) as exc:
                baselines.make_baseline(name, envs[name], **{field: value})
            assert f"{gains.__name__}.{field}" in str(exc.value), str(exc.value)
        tried["valid" if valid else "invalid"] += 1

    check()
    print(
        f"gains property: {tried['valid']} valid and {tried['invalid']} invalid inputs tried "
        f"over {len(_FIELDS)} (baseline, field) pairs"
    )
    assert tried["valid"] > 0 and tried["invalid"] > 0


def test_gains_property():
    """Every field of every baseline's gains: valid values build the baseline, invalid ones
    raise TypeError/ValueError naming ``Gains.field``."""
    _gains_property(max_examples=300, derandomize=True)


@pytest.mark.slow
def test_gains_property_long():
    _gains_property(max_examples=3000, derandomize=False)


def test_every_gain_refuses_every_generic_bad_value():
    """The deterministic sweep behind the property: each listed invalid value of every field."""
    n = 0
    for name, field in _FIELDS:
        gains = BASELINES[name].Gains
        for bad in _field_spec(gains, field)[1]:
            with pytest.raises((TypeError, ValueError), match=rf"{gains.__name__}\.{field}"):
                gains(**{field: bad})
            n += 1
    print(f"{n} invalid gains refused")
    assert n > 300


# -- NN weights: bounded by the projection ---------------------------------------------------
def test_project_weights():
    rng = np.random.default_rng(0)
    a = rng.normal(size=(3, 4, 5)) * np.array([1.0, 10.0, 100.0])[:, None, None]
    out = project_weights(a, 20.0)
    norms = np.sqrt((out**2).sum(axis=(1, 2)))
    assert np.array_equal(out[0], a[0])  # inside: untouched, bit for bit
    np.testing.assert_allclose(norms[1:], 20.0, rtol=1e-12)
    np.testing.assert_allclose(out[2] / np.linalg.norm(out[2]), a[2] / np.linalg.norm(a[2]))
    assert project_weights(a, math.inf) is a


LOW_GRIP = {
    "plant": "flexible",
    "epsilon": 1e-2,
    "grip": 0.2,
    "reference": "lemniscate",
    "scale": 1.5,
    "period": 15.0,
    "duration": 20.0,
    "max_error": 1e9,  # keep going after the robot loses the reference: the weights' worst case
    "observation": "measurement",
}


def _weight_norms(policy: Baseline, env: gym.Env, seed: int) -> tuple[np.ndarray, list[str]]:
    obs, _ = env.reset(seed=seed)
    norms, done = [], False
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        while not done:
            action = policy.predict(obs)[0]
            assert np.all(np.isfinite(action))
            obs, _, term, trunc, _ = env.step(action)
            s = policy._state
            assert np.all(np.isfinite(s["W"])) and np.all(np.isfinite(s["V"]))
            norms.append([np.linalg.norm(s["W"][0]), np.linalg.norm(s["V"][0])])
            done = term or trunc
    return np.array(norms), [str(w.message) for w in caught]


def test_nn_weights_stay_bounded_on_a_low_grip_flexible_lemniscate():
    """µ_f = 0.2, ε = 1e-2, the 1 m/s lemniscate: without the projection ‖V̂‖_F passes 1e86 in
    20 s (explicit Euler of the e-modification over-corrects once κ f ‖e_c‖ dt > 2, module
    docstring of baselines/nn_backstepping.py); with it both weight norms stay ≤ Z_B = 100 at
    every step, finite, and no warning at all (no numpy "invalid value", no divergence)."""
    env = gym.make("nh_envs/Tracking-v0", **LOW_GRIP)
    policy = baselines.make_baseline("nn_backstepping", env)
    bound = policy.gains.weight_bound
    norms, caught = _weight_norms(policy, env, seed=2)
    assert len(norms) == 1000
    assert norms.max() <= bound * (1 + 1e-12)
    assert norms.max() >= 0.999 * bound  # the projection is what holds them here
    assert caught == [] and not policy.diverged.any()
    free = baselines.make_baseline("nn_backstepping", env, weight_bound=math.inf)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        obs, _ = env.reset(seed=2)
        for _ in range(1000):
            obs, *_ = env.step(free.predict(obs)[0])
    assert np.linalg.norm(free._state["V"][0]) > 1e6  # the failure the projection prevents


def test_fierro_stabilization_nn_weights_stay_bounded_on_the_generic_parking():
    """``Parking-v0`` (pioneer_p3dx) drove the NN variant's weights to overflow; projected they
    stay finite and ≤ Z_B (the cart still runs away on some seeds: the row is then reported
    ``diverged`` and commands zero torque, but no non-finite number enters its state)."""
    env = gym.make("nh_envs/Parking-v0", observation="measurement")
    policy = baselines.make_baseline("fierro_stabilization", env)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        norms, _ = _weight_norms(policy, env, seed=0)
    assert norms.max() <= policy.gains.weight_bound * (1 + 1e-12)
    assert np.isfinite(policy._state["xr"]).all()


@pytest.mark.parametrize(
    ("env_id", "name", "measured"),
    [
        ("nh_envs/FierroLewis1997Line-v0", "nn_backstepping", (20.9, 33.5)),
        ("nh_envs/FierroLewis1997Vertical-v0", "nn_backstepping", (19.9, 49.5)),
        ("nh_envs/FierroLewis1997Parking-v0", "fierro_stabilization", (22.0, 52.2)),
    ],
)
def test_the_weight_bound_never_binds_in_the_paper_experiments(env_id, name, measured):
    """The paper runs (Fierro & Lewis (1997), §5) peak at the measured ``(‖Ŵ‖_F, ‖V̂‖_F)``, below
    Z_B / 1.5: the projection never acts there, so their numbers are the unprojected law's."""
    env = gym.make(env_id, observation="measurement")
    policy = baselines.make_baseline(name, env)
    norms, _ = _weight_norms(policy, env, seed=0)
    np.testing.assert_allclose(norms.max(axis=0), measured, atol=0.1)
    assert norms.max() < NNGains().weight_bound / 1.5
