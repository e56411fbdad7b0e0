"""Property-based fuzzing (Hypothesis) of the env's inputs and of the failure contract.

Properties over ``gym.make`` kwargs, reset options and actions:

* valid inputs are accepted;
* an invalid input raises ``ValueError`` or ``TypeError`` whose message names it;
* observations and rewards are always finite;
* ``info["numerical_failure"]`` is set exactly when the state went bad (an oracle steps the
  plant from the same state: it raised, or the new state is not valid).

Each test prints ``fuzz: N inputs tried`` (visible with ``pytest -s``) and asserts N > 0. The
bounded profile runs in the default tests; the long one is marked ``slow``.
"""

from __future__ import annotations

import importlib.util
import math
import warnings
from collections import Counter
from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import nh_envs  # noqa: F401
from nh_envs.dynamics.bounds import state_bounds
from nh_envs.params import PRESETS
from nh_envs.sim.config import MISMATCH_FIELDS
from nh_envs.sim.step import MATH_ERRORS
from nh_envs.vector import NonholonomicVectorEnv

HAVE_PYMUNK = importlib.util.find_spec("pymunk") is not None
BOUNDED = settings(
    max_examples=120,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
LONG = settings(
    max_examples=1500,
    deadline=None,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)

# -- strategies -------------------------------------------------------------------------------
reals = st.floats(allow_nan=False, allow_infinity=False)
BAD_NUMBERS = ["abc", "0.1", None, True, 1 + 2j, float("nan"), float("inf"), [0.1], {"a": 1}]


def _in(lo: float, hi: float) -> st.SearchStrategy[float]:
    return st.floats(lo, hi, allow_nan=False, allow_infinity=False)


#: kwarg -> strategy of valid values (on the tracking task, any plant)
VALID: dict[str, st.SearchStrategy[Any]] = {
    "robot": st.sampled_from(sorted(PRESETS)),
    "reference": st.sampled_from(["lemniscate", "circle", "line", "figure_eight", "sine"]),
    "dt": st.sampled_from([0.001, 0.02, 0.2]) | _in(1e-3, 1.0),
    "duration": _in(0.5, 30.0),
    "n_substeps": st.none() | st.integers(1, 4),
    "friction": st.none()
    | st.tuples(_in(0.0, 20.0), _in(0.0, 20.0))
    | st.fixed_dictionaries({"viscous": _in(0.0, 20.0)}),
    "mismatch": st.none() | st.dictionaries(st.sampled_from(MISMATCH_FIELDS), _in(0.5, 2.0)),
    "noise": st.none()
    | _in(0.0, 1e3)
    | st.fixed_dictionaries({"pose": _in(0.0, 1.0), "wheel_speeds": _in(0.0, 10.0)}),
    "observation": st.sampled_from(["task", "measurement"]),
    "action_delay": st.booleans(),
    "init_position": _in(0.0, 1e5),
    "init_heading": _in(0.0, 1e5),
    "initial_pose": st.none() | st.tuples(_in(-1e6, 1e6), _in(-1e6, 1e6), _in(-1e6, 1e6)),
    # |v|, |ω| <= 5: within the bounds of every preset at any valid friction and mismatch
    "initial_velocity": st.tuples(_in(-5.0, 5.0), _in(-5.0, 5.0)),
    "max_error": st.none() | _in(1e-3, 1e9),
    "disturbance": st.none()
    | st.sampled_from(["none", "constant", "sinusoid", "noise"])
    | st.fixed_dictionaries({"kind": st.just("noise"), "amplitude": _in(0.0, 1e3)}),
}

#: kwarg -> invalid values (each alone makes the kwargs invalid)
INVALID: dict[str, list[Any]] = {
    "robot": ["nope", 1, None, ["pioneer_p3dx"]],
    "reference": ["nope", 1, ["circle"]],
    "dt": [*BAD_NUMBERS, -1.0, 0.0, 2.0],
    "duration": [*BAD_NUMBERS, -1.0, 0.0, 3e4, 1e300],
    "n_substeps": [0, -1, 1.5, "2", True, 10**9],
    "friction": ["x", True, [1.0], [1.0, 2.0, 3.0], [-1.0, 0.0], [math.nan, 0.0], 1j, [2e6, 0.0]],
    "mismatch": ["x", [1.0], {"mass": "x"}, {"mass": -1.0}, {"mass": True}, {"nope": 1.0}],
    "noise": ["x", True, -1.0, math.nan, 1j, 1e300, {"pose": -1.0}, {"wheel_speeds": "x"}],
    "observation": ["foo", None, 1, True],
    "action_delay": ["false", 0, 1, None, "True"],
    "init_position": [None, "0.1", True, -1.0, math.nan, 1e300],
    "init_heading": [None, "0.1", True, -1.0, math.inf, 1e300],
    "initial_pose": ["x", [1.0, 2.0], [1e7, 0.0, 0.0], [math.nan, 0.0, 0.0], [True, 0.0, 0.0]],
    "initial_velocity": ["x", None, [1.0], [1e9, 0.0], [True, 0.0], ["0", 0.0]],
    "max_error": ["x", True, -1.0, 0.0, math.nan, 1j],
    "disturbance": ["nope", 1, {"kind": "x"}, {"kind": "constant", "amplitude": 1e300}],
    "plant": [["rigid"], "nope", None, 1],
    "epsilon": ["x", True, -1.0, 1e-100, 2.0, math.nan, 1j],
    "grip": ["x", True, 0.0, 1e-300, 1e200, math.nan],
}


@st.composite
def make_cases(draw: Callable[..., Any]) -> tuple[dict[str, Any], str | None]:
    """Valid kwargs of the tracking task, and at most one key replaced by an invalid value."""
    plants = ["rigid", "flexible", *(["pymunk"] if HAVE_PYMUNK else [])]
    kw: dict[str, Any] = {"plant": draw(st.sampled_from(plants))}
    for key in draw(st.lists(st.sampled_from(sorted(VALID)), unique=True, max_size=6)):
        kw[key] = draw(VALID[key])
    if kw.get("dt", 0.02) > kw.get("duration", 30.0):
        kw["duration"] = kw.get("dt", 0.02)
    if kw["plant"] == "flexible":
        eps = draw(st.sampled_from([0.0, 1e-8, 1e-3, 1.0]) | _in(1e-8, 1.0))
        kw["epsilon"] = eps
        if eps > 0 and draw(st.booleans()):
            kw["grip"] = draw(_in(1e-3, 10.0))
    bad: str | None = None
    if draw(st.booleans()):
        bad = draw(st.sampled_from(sorted(INVALID)))
        if bad == "grip":
            kw["plant"], kw["epsilon"] = "flexible", 1e-3
        elif bad == "epsilon":
            kw["plant"] = "flexible"
            kw.pop("grip", None)
        kw[bad] = draw(st.sampled_from(INVALID[bad]))
    return kw, bad


def actions(n: int | None = None) -> st.SearchStrategy[Any]:
    """Valid actions: real pairs of any magnitude (clipped), as arrays of float32, float64 or
    int, lists or tuples."""
    shape = (2,) if n is None else (n, 2)
    pair = st.lists(reals, min_size=2, max_size=2)
    if n is None:
        return st.one_of(
            pair.map(lambda v: np.asarray(v, dtype=np.float64)),
            st.lists(_in(-3.0, 3.0), min_size=2, max_size=2).map(
                lambda v: np.asarray(v, dtype=np.float32)
            ),
            st.lists(st.integers(-5, 5), min_size=2, max_size=2).map(np.asarray),
            pair,
            pair.map(tuple),
        )
    return st.lists(pair, min_size=n, max_size=n).map(lambda v: np.asarray(v).reshape(shape))


BAD_ACTIONS = [
    np.array([math.nan, 0.0]),
    np.array([0.0, math.inf]),
    np.array([1 + 1j, 0.0]),
    [1 + 0j, 0.0],
    np.array(["0.1", "0.2"]),
    ["0.1", 0.2],
    np.array([True, False]),
    [True, 0.5],
    np.array([0.1, 0.2], dtype=object),
    np.zeros(3),
    np.zeros((1, 2)),
    [[0.1, 0.2]],
    "ab",
    None,
    0.5,
    {"a": 1},
]


# -- the properties ----------------------------------------------------------------------------
def _oracle_bad(env: Any, a: np.ndarray) -> bool:
    """Whether the plant step from the env's current state goes bad (raises or is invalid),
    replaying the env's own inputs: the torque (with the delay) and the disturbance."""
    e = env.unwrapped
    st, dist = e.episode_state, e.constants.disturbance
    act = np.clip(np.asarray(a, dtype=float).reshape(2), -1.0, 1.0)
    if e.config.action_delay:
        act = np.asarray(st.prev_action if st.k > 0 else (0.0, 0.0))
    lim = e.true_robot.torque_limit
    torque = (float(act[0]) * lim, float(act[1]) * lim)
    d = dist(st.t) if dist is not None else (0.0, 0.0)
    try:
        s_new, _ = e.plant.step_scalar(e.state, torque, d, e.true_robot, e.config.dt)
    except MATH_ERRORS:
        return True
    return not e.plant.is_valid_scalar(s_new, e.true_robot, state_bounds(e.true_robot))


def _rollout(env: Any, acts: list[Any], seed: int, counter: Counter | None = None) -> int:
    """Reset and step with ``acts``; check finiteness and the failure flag against the
    oracle. Returns the steps made."""
    obs, _ = env.reset(seed=seed)
    assert np.all(np.isfinite(obs))
    for k, a in enumerate(acts):
        bad = _oracle_bad(env, a)
        obs, r, te, tr, info = env.step(a)
        assert np.all(np.isfinite(obs)) and math.isfinite(r)
        assert info["numerical_failure"] == bad, (k, bad)
        if bad and counter is not None:
            counter["flagged"] += 1
        if not bad:
            assert np.all(np.isfinite(info["measurement_vector"]))
        if te or tr:
            return k + 1
    return len(acts)


def _check_names(exc: BaseException, *keys: str) -> None:
    """The error is a TypeError or ValueError naming (one of) the invalid input(s)."""
    assert isinstance(exc, (TypeError, ValueError)), repr(exc)
    assert any(key in str(exc) for key in keys), (keys, str(exc))


def _run(prop: Callable[[], None], counter: Counter, what: str) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # infeasible references, the env checker
        prop()
    detail = ", ".join(f"{k} {v}" for k, v in sorted(counter.items()) if k != "inputs")
    print(f"fuzz: {counter['inputs']} inputs tried ({what}{': ' + detail if detail else ''})")
    assert counter["inputs"] > 0


def _make_property(profile: settings) -> None:
    counter: Counter = Counter()

    @profile
    @given(
        case=make_cases(),
        acts=st.lists(actions(), min_size=1, max_size=12),
        seed=st.integers(0, 2**16),
    )
    def prop(case: tuple[dict[str, Any], str | None], acts: list[Any], seed: int) -> None:
        counter["inputs"] += 1
        kw, bad = case
        if bad is not None:
            with pytest.raises((TypeError, ValueError)) as info:
                env = gym.make("nh_envs/Tracking-v0", disable_env_checker=True, **kw)
                env.reset(seed=seed)
            _check_names(info.value, bad)
            counter["invalid"] += 1
            return
        env = gym.make("nh_envs/Tracking-v0", disable_env_checker=True, **kw)
        counter["steps"] += _rollout(env, acts, seed, counter)
        counter["valid"] += 1

    _run(prop, counter, "gym.make kwargs")


def _options_property(profile: settings) -> None:
    counter: Counter = Counter()
    env = gym.make("nh_envs/Tracking-v0", disable_env_checker=True)
    b = state_bounds(env.unwrapped.true_robot)
    valid_pose = st.tuples(_in(-1e6, 1e6), _in(-1e6, 1e6), _in(-1e6, 1e6))
    valid_vel = st.tuples(_in(-b.speed, b.speed), _in(-b.yaw_rate, b.yaw_rate))
    bad_pose = st.sampled_from(
        [*BAD_NUMBERS, [0.0, 0.0], [1e39, 0.0, 0.0], [0.0, 2e6, 0.0], [0.0, 0.0, 1e300]]
    )
    bad_vel = st.sampled_from([*BAD_NUMBERS, [0.0], [2 * b.speed, 0.0], [0.0, 2 * b.yaw_rate]])

    @profile
    @given(
        pose=st.none() | valid_pose | bad_pose.map(lambda v: ("bad", v)),
        vel=st.none() | valid_vel | bad_vel.map(lambda v: ("bad", v)),
        extra=st.booleans(),
        acts=st.lists(actions(), max_size=5),
    )
    def prop(pose: Any, vel: Any, extra: bool, acts: list[Any]) -> None:
        counter["inputs"] += 1
        options: dict[str, Any] = {}
        bad: list[str] = []
        for key, v in (("pose", pose), ("velocity", vel)):
            if isinstance(v, tuple) and len(v) == 2 and v[0] == "bad":
                options[key] = v[1]
                bad.append(f"options['{key}']")
            elif v is not None:
                options[key] = v
        if extra and not bad and not options:
            options["speed"] = 1.0
            bad.append("unknown key")
        if bad:
            with pytest.raises((TypeError, ValueError)) as info:
                env.reset(seed=0, options=options)
            _check_names(info.value, *bad)
            return
        if not options:
            _rollout(env, acts, 0)
            return
        obs, _ = env.reset(seed=0, options=options)
        assert np.all(np.isfinite(obs))
        for a in acts:
            obs, r, te, _, info = env.step(a)
            assert np.all(np.isfinite(obs)) and math.isfinite(r)
            if te:
                break

    _run(prop, counter, "reset options")


def _actions_property(profile: settings) -> None:
    counter: Counter = Counter()
    env = gym.make("nh_envs/Tracking-v0", disable_env_checker=True)
    venv = NonholonomicVectorEnv(3)

    @profile
    @given(
        good=actions(),
        vgood=actions(3),
        bad=st.sampled_from(BAD_ACTIONS),
        row=st.integers(0, 2),
    )
    def prop(good: Any, vgood: np.ndarray, bad: Any, row: int) -> None:
        counter["inputs"] += 1
        env.reset(seed=0)
        obs, r, *_ = env.step(good)
        assert np.all(np.isfinite(obs)) and math.isfinite(r)
        with pytest.raises((TypeError, ValueError)) as info:
            env.step(bad)
        _check_names(info.value, "action")
        venv.reset(seed=0)
        vobs, vr, *_ = venv.step(vgood)
        assert np.all(np.isfinite(vobs)) and np.all(np.isfinite(vr))
        rows: list[Any] = [list(x) for x in np.asarray(vgood)]
        rows[row] = bad
        with pytest.raises((TypeError, ValueError)) as info:
            venv.step(rows)
        _check_names(info.value, "action")

    _run(prop, counter, "actions")


def _contract_property(profile: settings) -> None:
    """The same (possibly diverging) episode in the single and the vector env: the same flags,
    the same observations (to round-off), never a non-finite one."""
    counter: Counter = Counter()

    @profile
    @given(
        robot=st.sampled_from(sorted(PRESETS)),
        plant=st.sampled_from(["rigid", "flexible"]),
        dt=st.sampled_from([0.02, 0.2]),
        cv=st.sampled_from([0.0, 1.0, 10.0]) | _in(0.0, 20.0),
        pattern=st.sampled_from(["spin", "forward", "random"]),
        seed=st.integers(0, 1000),
    )
    def prop(robot: str, plant: str, dt: float, cv: float, pattern: str, seed: int) -> None:
        counter["inputs"] += 1
        kw = {"robot": robot, "plant": plant, "dt": dt, "duration": 40 * dt}
        kw.update(friction=(cv, 0.0), max_error=1e9)
        rng = np.random.default_rng(seed)
        fixed = {"spin": (1.0, -1.0), "forward": (1.0, 1.0)}
        acts = [
            np.asarray(fixed.get(pattern) or rng.uniform(-1, 1, 2), dtype=np.float32)
            for _ in range(40)
        ]
        env = gym.make("nh_envs/Tracking-v0", disable_env_checker=True, **kw)
        venv = NonholonomicVectorEnv(1, **kw)
        obs, _ = env.reset(seed=seed)
        vobs, _ = venv.reset(seed=seed)
        np.testing.assert_allclose(vobs[0], obs, rtol=1e-6, atol=1e-6)
        for a in acts:
            obs, r, te, tr, info = env.step(a)
            vobs, vr, vte, vtr, vinfo = venv.step(a[None, :])
            assert np.all(np.isfinite(obs)) and np.all(np.isfinite(vobs))
            assert bool(vinfo["numerical_failure"][0]) == info["numerical_failure"]
            counter["flagged"] += info["numerical_failure"]
            counter["steps"] += 1
            assert (bool(vte[0]), bool(vtr[0])) == (te, tr)
            scale = max(1.0, float(np.max(np.abs(obs))))
            np.testing.assert_allclose(vobs[0], obs, rtol=1e-4, atol=1e-5 * scale)
            if te or tr:
                break

    _run(prop, counter, "single vs vector failure contract")


# -- the tests: a bounded profile by default, a long one under -m slow --------------------------
PROPERTIES = {
    "make": _make_property,
    "options": _options_property,
    "actions": _actions_property,
    "contract": _contract_property,
}


@pytest.mark.parametrize("name", sorted(PROPERTIES))
def test_fuzz_bounded(name: str) -> None:
    PROPERTIES[name](BOUNDED)


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(PROPERTIES))
def test_fuzz_long(name: str) -> None:
    PROPERTIES[name](LONG)
