"""The numerical-failure contract (nh_envs.dynamics.bounds, nh_envs.sim.step) and the input ranges.

One rule in both envs: a step whose plant raises a math error, whose new state is not valid
(not finite, or beyond the physical bounds) or whose observation would overflow float32 ends
the episode with ``info["numerical_failure"]``, reward 0 and the last valid observation.
"""

from __future__ import annotations

import importlib.util
import math
import pathlib
import sys
import tracemalloc
import warnings

import gymnasium as gym
import numpy as np
import pytest

import nh_envs  # noqa: F401
from nh_envs.dynamics import make_plant, rigid
from nh_envs.dynamics.bounds import (
    NOMINAL_TOP_SPEED,
    POSITION_BOUND,
    SPEED_FACTOR,
    state_bounds,
    top_speed,
)
from nh_envs.dynamics.inputs import Inputs
from nh_envs.env import NonholonomicEnv
from nh_envs.params import PRESETS, ROBOT_RANGES, RobotParams, stack_params
from nh_envs.references import Reference, RefSample, make_reference
from nh_envs.references import base as ref_base
from nh_envs.registration import ENV_IDS
from nh_envs.validation import InvalidTypeError
from nh_envs.vector import NonholonomicVectorEnv

P3DX = PRESETS["pioneer_p3dx"]
FL = PRESETS["fierro_lewis"]
HAVE_PYMUNK = importlib.util.find_spec("pymunk") is not None
SPIN = np.array([1.0, -1.0], dtype=np.float32)


@pytest.fixture(autouse=True)
def _quiet():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # infeasible references at high friction
        yield


# -- the bounds -------------------------------------------------------------------------------
def test_top_speed_and_bounds_of_a_robot() -> None:
    assert top_speed(P3DX) == NOMINAL_TOP_SPEED  # no viscous friction: the nominal top speed
    hi = P3DX.replace(viscous_friction=10.0)
    assert top_speed(hi) == pytest.approx(P3DX.wheel_radius * P3DX.torque_limit / 10.0)
    assert top_speed(P3DX.replace(viscous_friction=1e-6)) == NOMINAL_TOP_SPEED  # capped
    b = state_bounds(hi)
    v = SPEED_FACTOR * top_speed(hi)
    assert b == pytest.approx((POSITION_BOUND, v, v / P3DX.half_track, 2 * v / P3DX.wheel_radius))
    batched = state_bounds(stack_params([P3DX, hi]))
    for got, one, two in zip(batched, state_bounds(P3DX), b):
        np.testing.assert_allclose(got, [one, two])


def _random_states(plant, n: int, rng: np.random.Generator) -> np.ndarray:
    """States of every magnitude, some beyond the bounds, some NaN or inf."""
    s = rng.normal(size=(n, plant.state_dim)) * rng.choice([1.0, 1e3, 1e5, 1e7], (n, 1))
    s[rng.random(n) < 0.1, 0] = rng.choice([2e6, -3e6, np.nan, np.inf])
    s[rng.random(n) < 0.05, 2] = np.inf
    s[rng.random(n) < 0.05, -1] = np.nan
    return s


@pytest.mark.parametrize("name", ["rigid", "flexible", *(["pymunk"] if HAVE_PYMUNK else [])])
def test_is_valid_batched_and_scalar_agree(name: str) -> None:
    plant = make_plant(name)
    rng = np.random.default_rng(0)
    states = _random_states(plant, 400, rng)
    b = state_bounds(P3DX)
    batched = plant.is_valid(states, P3DX, b)
    scalar = [plant.is_valid_scalar(tuple(map(float, s)), P3DX, b) for s in states]
    np.testing.assert_array_equal(batched, scalar)
    assert 0 < batched.sum() < len(states)  # both kinds were drawn
    assert plant.is_valid(plant.initial_state(np.zeros((1, 3)), np.zeros((1, 2)), P3DX)[0], P3DX)


# -- the blow-ups of the issue, flagged the same way in both envs -------------------------------
def _single_run(kw: dict, actions, seed: int, steps: int):
    env = gym.make("nh_envs/Tracking-v0", disable_env_checker=True, **kw)
    obs, _ = env.reset(seed=seed)
    out = [obs]
    for k in range(steps):
        obs, r, te, tr, info = env.step(actions(k))
        assert np.all(np.isfinite(obs)) and math.isfinite(r)
        out.append(obs)
        if te or tr:
            return out, k, bool(info["numerical_failure"]), r
    return out, steps, False, r


@pytest.mark.parametrize(
    "kw",
    [
        {"friction": (10.0, 0.0)},  # explicit RK4 far past its stability limit
        {"robot": "fierro_lewis", "friction": (10.0, 0.0), "max_error": 1e9},
        {"plant": "flexible", "robot": "fierro_lewis", "max_error": 1e9},  # v ≈ 1e12 m/s
    ],
)
def test_blow_up_is_flagged_alike_in_single_and_vector_env(kw: dict) -> None:
    """The state diverges under full opposite torques: the episode ends flagged, the
    observation is never non-finite, and the vector env flags the same step."""
    kw = {**kw, "duration": 6.0}
    n = 2
    acts = [lambda k: SPIN, lambda k: np.zeros(2, dtype=np.float32)]  # row 1: standstill
    singles = [_single_run(kw, acts[i], 5 + i, 400) for i in range(n)]
    obs, k_fail, flagged, r = singles[0]
    assert flagged and r == 0.0 and k_fail < 300
    np.testing.assert_array_equal(obs[-1], obs[-2])  # the last valid observation again
    assert not singles[1][2]  # standing still does not diverge
    venv = NonholonomicVectorEnv(n, **kw)
    vobs, _ = venv.reset(seed=5)
    for k in range(k_fail + 1):
        a = np.stack([acts[i](k) for i in range(n)])
        vobs, vr, vte, vtr, info = venv.step(a)
        assert np.all(np.isfinite(vobs)) and np.all(np.isfinite(vr))
        np.testing.assert_allclose(vobs[0], obs[k + 1], rtol=1e-5, atol=1e-5)
        assert bool(info["numerical_failure"][0]) == (k == k_fail)
        assert not info["numerical_failure"][1]
    assert vte[0] and vr[0] == 0.0 and math.isnan(info["position_error"][0])


@pytest.mark.parametrize("exc", [ValueError("math domain error"), ZeroDivisionError, OverflowError])
def test_math_errors_of_the_scalar_path_are_flagged(monkeypatch, exc) -> None:
    env = NonholonomicEnv("tracking", reference="circle", duration=2.0)
    obs0, _ = env.reset(seed=0)

    def boom(*args, **kwargs):
        raise exc

    monkeypatch.setattr(env.plant, "advance_scalar", boom)
    obs, r, term, trunc, info = env.step(np.zeros(2))
    assert term and not trunc and info["numerical_failure"] and r == 0.0
    np.testing.assert_array_equal(obs, obs0)


def test_the_rigid_scalar_path_raises_where_numpy_gives_nan() -> None:
    """Why the single env catches: ``math.cos(inf)`` is a domain error."""
    s = (0.0, 0.0, math.inf, 0.0, 0.0, 0.0, 0.0)
    with pytest.raises(ValueError, match="math domain"):
        rigid.step_components(s, Inputs(0.0, 0.0), P3DX, 0.02, 1, math)
    with np.errstate(invalid="ignore"):
        out = rigid.advance(np.array([s]), np.zeros((1, 2)), P3DX, 0.02, 1)
    assert not make_plant("rigid").is_valid(out, P3DX)[0]


def test_a_state_beyond_the_bounds_is_a_failure(monkeypatch) -> None:
    env = NonholonomicEnv("tracking", reference="circle", duration=2.0)
    env.reset(seed=0)
    far = (2e6, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)  # finite, but 2000 km away
    monkeypatch.setattr(env.plant, "advance_scalar", lambda *a, **k: (far, {}))
    assert env.step(np.zeros(2))[4]["numerical_failure"]
    venv = NonholonomicVectorEnv(3, reference="circle", duration=2.0)
    venv.reset(seed=0)
    real_step = venv.plant.advance

    def step(state, *args):
        out, events = real_step(state, *args)
        out = out.copy()
        out[1, rigid.V] = 1e5  # 10x the speed bound
        return out, events

    monkeypatch.setattr(venv.plant, "advance", step)
    _, r, te, _, info = venv.step(np.zeros((3, 2)))
    np.testing.assert_array_equal(info["numerical_failure"], [False, True, False])
    np.testing.assert_array_equal(te, [False, True, False])
    assert r[1] == 0.0


class _Runaway(Reference):
    """A custom reference that jumps beyond float32 after 1.2 s (finite in float64)."""

    def sample(self, t, m=math):
        far = np.where(np.asarray(t) > 1.2, 1e39, 0.0) if m is np else (1e39 if t > 1.2 else 0.0)
        z = 0.0 * t
        return RefSample(far, z, z, 0.5 + z, z, z, z, z)

    def position(self, t, m=math):
        return self.sample(t, m).x, 0.0 * t


def test_float32_overflow_of_the_observation_is_a_failure() -> None:
    """The 1 s look-ahead point crosses float32's range first: the step is flagged, in the
    single and the vector env alike, and no observation is ever inf."""
    env = NonholonomicEnv("tracking", reference=_Runaway(), duration=4.0)
    env.reset(seed=0)
    flags = []
    for _ in range(20):
        obs, r, te, tr, info = env.step(np.zeros(2))
        assert np.all(np.isfinite(obs)) and np.all(np.isfinite(info.get("measurement_vector", 0)))
        flags.append(info["numerical_failure"])
        if te:
            break
    assert flags[-1] and not any(flags[:-1]) and 5 < len(flags) < 20
    venv = NonholonomicVectorEnv(2, reference=_Runaway(), duration=4.0)
    venv.reset(seed=0)
    for flag in flags:
        vobs, _, vte, _, vinfo = venv.step(np.zeros((2, 2)))
        assert np.all(np.isfinite(vobs)) and np.all(np.isfinite(vinfo["measurement_vector"]))
        assert list(vinfo["numerical_failure"]) == [flag, flag]
    assert vte.all()


# -- starts, robots and plant options out of range are refused ---------------------------------
@pytest.mark.parametrize(
    ("options", "name"),
    [
        ({"pose": (1e39, 0.0, 0.0)}, "options['pose']"),
        ({"pose": (0.0, 2e6, 0.0)}, "options['pose']"),
        ({"pose": (0.0, 0.0, 1e300)}, "options['pose']"),
        ({"velocity": (2e4, 0.0)}, "options['velocity']"),
        ({"velocity": (0.0, 1e6)}, "options['velocity']"),
    ],
)
def test_reset_refuses_a_start_beyond_the_bounds(options: dict, name: str) -> None:
    env = gym.make("nh_envs/Tracking-v0")
    with pytest.raises(ValueError, match=name.replace("[", r"\[")):
        env.reset(seed=0, options=options)
    venv = NonholonomicVectorEnv(2)
    with pytest.raises(ValueError, match=name.replace("[", r"\[")):
        venv.reset(seed=0, options=options)


def test_start_kwargs_beyond_the_bounds_are_refused() -> None:
    with pytest.raises(ValueError, match="initial_pose"):
        gym.make("nh_envs/Tracking-v0", initial_pose=(1e7, 0.0, 0.0))
    with pytest.raises(ValueError, match="initial_velocity"):  # bound: 1e3 x 0.0285 m/s
        gym.make("nh_envs/Tracking-v0", friction=(10.0, 0.0), initial_velocity=(30.0, 0.0))
    gym.make("nh_envs/Tracking-v0", friction=(10.0, 0.0), initial_velocity=(20.0, 0.0))


@pytest.mark.parametrize("field", sorted(ROBOT_RANGES))
def test_robot_fields_out_of_range_are_refused(field: str) -> None:
    lo, hi = ROBOT_RANGES[field]
    base = P3DX.replace(com_offset=0.0)
    for v in (lo, hi):
        assert getattr(base.replace(**{field: v}), field) == v
    for v in (hi * 1.01 + 1.0, lo - abs(lo) - 1e-3, math.inf, "1.0", True):
        with pytest.raises(ValueError, match=f"RobotParams.{field}"):
            base.replace(**{field: v})


@pytest.mark.parametrize(
    ("kw", "name"),
    [
        ({"epsilon": 1e-100, "grip": 0.5}, "epsilon"),
        ({"epsilon": 1e-3, "grip": 1e200}, "grip"),
        ({"epsilon": 2.0}, "epsilon"),
        ({"epsilon": 1e-3, "grip": 1e-300}, "grip"),
        ({"epsilon": "1e-3"}, "epsilon"),
        ({"epsilon": True}, "epsilon"),
        ({"epsilon": 1e-3, "grip": "x"}, "grip"),
    ],
)
def test_flexible_options_out_of_range_are_refused(kw: dict, name: str) -> None:
    with pytest.raises(ValueError, match=name):
        gym.make("nh_envs/Tracking-v0", plant="flexible", **kw)


@pytest.mark.parametrize("eps", [1e-8, 1.0])
@pytest.mark.parametrize("grip", [None, 1e-3, 10.0])
def test_flexible_plant_at_the_ends_of_its_ranges(eps: float, grip: float | None) -> None:
    """No ZeroDivisionError or OverflowError at any accepted (ε, grip), on the robots at the
    ends of their ranges too: from a valid state a step never raises."""
    plant = make_plant("flexible", epsilon=eps, grip=grip)
    robots = [
        *PRESETS.values(),
        RobotParams(1e-3, 1e-6, 1e-3, 1e-3, 1e6),  # light, tiny, strong
        RobotParams(1e6, 1e6, 10.0, 100.0, 1e-6, wheel_inertia=1e3),  # heavy, huge, weak
    ]
    steps = 0
    for robot in robots:
        b = state_bounds(robot)
        for dt in (0.001, 0.2):
            s0 = plant.initial_state(np.zeros((1, 3)), np.zeros((1, 2)), robot)[0][0]
            s = tuple(map(float, s0))
            for k in range(10):
                lim = robot.torque_limit
                s, _ = plant.step_scalar(s, (lim, -lim if k % 2 else lim), (0.0, 0.0), robot, dt)
                steps += 1
                if not plant.is_valid_scalar(s, robot, b):
                    break
    assert steps >= 2 * len(robots)


# -- typed inputs of the issue ---------------------------------------------------------------
@pytest.mark.parametrize(
    ("kw", "name"),
    [
        ({"dt": "abc"}, "dt"),
        ({"friction": "x"}, "friction"),
        ({"mismatch": {"mass": "x"}}, "mismatch"),
        ({"init_position": None}, "init_position"),
        ({"plant": ["rigid"]}, "plant"),
        ({"action_delay": "false"}, "action_delay"),
        ({"duration": 3e4}, "duration"),
        ({"duration": 1e300}, "duration"),
        ({"dt": 5.0}, "dt"),
        ({"noise": 1e300}, "noise"),
        ({"init_position": 1e300}, "init_position"),
        ({"n_substeps": 10**9}, "n_substeps"),
        ({"disturbance": {"kind": "constant", "amplitude": 1e300}}, "amplitude"),
        ({"speed": 1e300}, "speed"),
    ],
)
def test_bad_kwargs_name_the_input(kw: dict, name: str) -> None:
    with pytest.raises((TypeError, ValueError), match=name):
        gym.make("nh_envs/Tracking-v0", **kw)


def test_bad_path_speed_names_the_input() -> None:
    for bad in ("0.5", True, 1 + 2j, 1e300, 0.0, [0.1, 0.2, 0.3]):
        with pytest.raises((TypeError, ValueError), match="path_speed"):
            gym.make("nh_envs/PathFollowing-v0", path_speed=bad)


@pytest.mark.parametrize(
    "bad",
    [
        np.array([1 + 1j, 0.0]),
        [1 + 0j, 0.0],
        np.array(["0.1", "0.2"]),
        ["0.1", "0.2"],
        np.array([True, False]),
        [True, 0.5],
        np.array([0.1, 0.2], dtype=object),
        np.zeros((1, 2)),
        [[0.1, 0.2]],
        "ab",
        None,
        {"a": 1},
    ],
)
def test_bad_actions_name_the_action(bad) -> None:
    env = gym.make("nh_envs/Tracking-v0", disable_env_checker=True)
    env.reset(seed=0)
    with pytest.raises((TypeError, ValueError), match="action"):
        env.step(bad)
    venv = NonholonomicVectorEnv(2)
    venv.reset(seed=0)
    with pytest.raises((TypeError, ValueError), match="action"):
        venv.step([bad, bad])


def test_real_actions_of_any_real_dtype_are_accepted() -> None:
    env = gym.make("nh_envs/Tracking-v0", disable_env_checker=True)
    env.reset(seed=0)
    ref = env.step(np.array([0.5, -0.25]))[0]
    for a in ([0.5, -0.25], (0.5, -0.25), np.array([0.5, -0.25], dtype=np.float32)):
        env.reset(seed=0)
        np.testing.assert_array_equal(env.step(a)[0], ref)
    env.reset(seed=0)
    env.step(np.array([1, -1]))  # integers
    with pytest.raises(InvalidTypeError):
        env.step(np.array([True, False]))


# -- the feasibility check costs bounded memory ------------------------------------------------
def test_feasibility_check_is_chunked_with_the_same_verdict(monkeypatch) -> None:
    refs = [make_reference(kw["reference"]) for kw in ENV_IDS.values() if "reference" in kw]
    refs += [make_reference("random_spline", seed=3), make_reference("circle", speed=3.0)]
    for robot in PRESETS.values():
        for ref in refs:
            chunked = ref.feasibility(robot, 200.0)
            monkeypatch.setattr(ref_base, "_CHUNK", 10**9)
            whole = ref.feasibility(robot, 200.0)
            monkeypatch.setattr(ref_base, "_CHUNK", 65_536)
            assert chunked == whole
    tracemalloc.start()
    make_reference("lemniscate").feasibility(P3DX, 1e4)  # 1e6 samples
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert peak < 64e6, peak


# -- a few thousand steps of the stress run -----------------------------------------------------
def _stress_module():
    path = pathlib.Path(__file__).resolve().parents[1] / "benchmarks" / "stress.py"
    spec = importlib.util.spec_from_file_location("nh_stress", path)
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod  # dataclasses look their module up
    spec.loader.exec_module(mod)
    return mod


def test_stress_run_small() -> None:
    stress = _stress_module()
    grid = [
        (plant, robot, dt, friction)
        for plant in ("rigid", "flexible")
        for robot in ("pioneer_p3dx", "fierro_lewis")
        for dt in (0.02, 0.2)
        for friction in (None, (10.0, 0.0))
    ]
    if HAVE_PYMUNK:
        grid += [("pymunk", "pioneer_p3dx", 0.02, (10.0, 0.0))]
    counts = stress.stress(steps=4000, grid=grid)
    total = stress.Counts()
    for c in counts.values():
        total.add(c)
    print(stress.table(counts))
    assert total.steps >= 3000 and total.failures > 0
    assert total.unflagged == 0 and total.exceptions == 0, total.messages[:5]
