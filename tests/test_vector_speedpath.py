"""The vector env's fast paths give the numbers of the formulas they stand for, bit for bit:
the tabulated reference (nh_envs.references.table), the rigid RK4 on the stacked state, the
saturation without np.clip's wrapper, the one-copy column assembly, the optional
measurement infos."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import nh_envs  # noqa: F401
from nh_envs.dynamics import rigid
from nh_envs.dynamics.inputs import Inputs
from nh_envs.params import get_robot
from nh_envs.references import REFERENCES, make_reference
from nh_envs.references.table import MAX_TABLE_STEPS, TabulatedReference, tabulable
from nh_envs.vector import NonholonomicVectorEnv, _columns

DT = 0.02


def _references():
    out = []
    for name, cls in REFERENCES.items():
        out.append(make_reference(name))
        if "reverse" in cls.__dataclass_fields__:
            out.append(make_reference(name, reverse=True))
    out.append(REFERENCES["random_spline"].random(5))
    return out


@pytest.mark.parametrize("ref", _references(), ids=lambda r: type(r).__name__)
def test_table_is_the_reference_formula(ref):
    """Every built-in reference, looked up at the rows k of the table, is the formula at
    k * dt on an (N,) array, bit for bit (any N, any k, repeated k)."""
    steps = 1500
    assert tabulable(ref, steps)
    tab = TabulatedReference(ref, DT, steps)
    rng = np.random.default_rng(0)
    for n in (1, 3, 8, 64):
        k = rng.integers(0, steps + 1, n)
        k[0] = steps
        t = k * DT
        tab.bind(t, k)
        got, want = tab.sample(t, np), ref.sample(t, np)
        for f in ("x", "y", "theta", "v", "omega", "dv", "domega", "ddomega"):
            np.testing.assert_array_equal(getattr(got, f), getattr(want, f), err_msg=f)
    # unbound times, scalars and positions are the reference's own
    t = np.array([0.1, 0.7])
    assert tab.sample(t, np).x.tolist() == ref.sample(t, np).x.tolist()
    assert tab.sample(0.3, math).x == ref.sample(0.3, math).x
    assert tab.position(0.3, math) == ref.position(0.3, math)
    assert tab.period == ref.period  # everything else is delegated


def test_table_bounds():
    ref = make_reference("circle")
    assert not tabulable(ref, MAX_TABLE_STEPS + 1)
    assert not tabulable(object(), 10)
    tab = TabulatedReference(ref, DT, 10)
    k = np.array([3, 11])  # beyond the table: the formula
    t = k * DT
    tab.bind(t, k)
    np.testing.assert_array_equal(tab.sample(t, np).x, ref.sample(t, np).x)


def _rollout(venv, steps, seed):
    rng = np.random.default_rng(seed)
    out = [venv.reset(seed=seed)]
    for i in range(steps):
        out.append(venv.step(rng.uniform(-1.2, 1.2, (venv.num_envs, 2))))
        if i == steps // 2:
            out.append(venv.reset_rows(np.array([0])))
    return out


def _equal(a, b):
    if isinstance(a, dict):
        assert a.keys() == b.keys()
        for k in a:
            _equal(a[k], b[k])
    elif isinstance(a, (tuple, list)):
        assert len(a) == len(b)
        for x, y in zip(a, b):
            _equal(x, y)
    else:
        np.testing.assert_array_equal(a, b)
        assert np.asarray(a).dtype == np.asarray(b).dtype


@pytest.mark.parametrize(
    "kw",
    [
        {"duration": 0.6},
        {"duration": 0.5, "noise": 0.02},
        {"duration": 0.5, "reference": "random_spline", "disturbance": "sinusoid"},
        {"duration": 0.5, "plant": "flexible", "observation": "measurement"},
        {"duration": 1.0, "max_error": 0.05},
    ],
)
def test_vector_env_with_and_without_the_table(kw):
    """The batched env with its reference table steps exactly as without it."""
    fast = gym.make_vec(
        "nh_envs/Tracking-v0", num_envs=4, vectorization_mode="vector_entry_point", **kw
    )
    slow = gym.make_vec(
        "nh_envs/Tracking-v0", num_envs=4, vectorization_mode="vector_entry_point", **kw
    )
    u = slow.unwrapped
    assert isinstance(u, NonholonomicVectorEnv) and u._ref_table is not None
    u._ref_table, u._step_task = None, u.task
    _equal(_rollout(fast, 60, 3), _rollout(slow, 60, 3))


def test_measurement_info_off_changes_nothing_else():
    a = gym.make_vec("nh_envs/Tracking-v0", num_envs=3, vectorization_mode="vector_entry_point")
    b = gym.make_vec("nh_envs/Tracking-v0", num_envs=3, vectorization_mode="vector_entry_point")
    b.unwrapped.measurement_info = False
    ra, rb = _rollout(a, 20, 1), _rollout(b, 20, 1)
    drop = ("measurement", "measurement_vector", "_measurement", "_measurement_vector")
    for x, y in zip(ra, rb):
        x, y = list(x), list(y)
        assert all(k not in y[-1] for k in drop)
        x[-1] = {k: v for k, v in x[-1].items() if k not in drop}
        _equal(x, y)


def test_stacked_rk4_is_the_per_component_rk4():
    """rigid.advance (RK4 on the (7, N) stacked state) == RK4 on the 7 (N,) components."""
    rng = np.random.default_rng(2)
    for robot, n_sub in (
        (get_robot("pioneer_p3dx"), 1),
        (get_robot("pioneer_p3dx").replace(coulomb_friction=0.3), 8),
    ):
        for n in (1, 5, 40):
            s = rng.normal(size=(n, 7))
            tau = rigid.saturate(rng.uniform(-3, 3, (n, 2)), robot)
            d = rng.normal(size=(n, 2))
            comp = rigid.step_components(tuple(s.T), Inputs(*tau.T, *d.T), robot, DT, n_sub, np)
            np.testing.assert_array_equal(
                rigid.advance(s, tau, robot, DT, n_sub, d), np.stack(comp, axis=-1)
            )


def test_saturate_is_np_clip():
    rng = np.random.default_rng(4)
    tau = rng.uniform(-50, 50, (30, 2))
    tau[0] = (-0.0, 0.0)
    robot = get_robot("pioneer_p3dx")
    lim = robot.torque_limit
    out = rigid.saturate(tau, robot)
    np.testing.assert_array_equal(out, np.clip(tau, -lim, lim))
    assert np.signbit(out[0, 0]) and out.dtype == np.float64

    class Batched:
        torque_limit = rng.uniform(1, 20, 30)

    want = np.clip(tau, -Batched.torque_limit[:, None], Batched.torque_limit[:, None])
    np.testing.assert_array_equal(rigid.saturate(tau, Batched), want)


def test_columns_fast_and_general_paths():
    rng = np.random.default_rng(5)
    cols = [rng.normal(size=4) for _ in range(6)]
    cols[2] = rng.normal(size=(4, 3))[:, 1]  # a strided column
    want = np.empty((4, 6))
    for j, c in enumerate(cols):
        want[:, j] = c
    got = _columns(cols, 4)
    np.testing.assert_array_equal(got, want)
    assert got.flags.c_contiguous
    mixed = [*cols[:3], 0.5, *cols[3:]]  # a scalar column: the general path
    np.testing.assert_array_equal(_columns(mixed, 4)[:, 3], np.full(4, 0.5))
    np.testing.assert_array_equal(_columns([1.0, 2.0], 1), [[1.0, 2.0]])
