"""The native vector env's three autoreset modes equal ``SyncVectorEnv``'s of single envs.

In every mode (``NEXT_STEP``, ``SAME_STEP``, ``DISABLED``) ``gym.make_vec(id, num_envs=N,
vectorization_mode="vector_entry_point", autoreset_mode=mode)`` and
``SyncVectorEnv([gym.make(id)] * N, autoreset_mode=mode)`` give, on the same seeds and actions:
the same observations bit for bit (two runs of code on one machine), rewards to 1e-12, the same
terminations and truncations, the same info keys (Gymnasium's ``"_k"`` masks included) with the
same values where the masks are set, and the same ``final_obs`` (``SAME_STEP``). The rows end at
different steps (a small ``max_error`` under random actions), and one masked reset
(``reset(seed=..., options={"reset_mask": ...})``) runs in the middle of each rollout.
"""

from __future__ import annotations

from collections.abc import Mapping
from functools import partial
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, SyncVectorEnv

import nh_envs  # noqa: F401  (registers the ids)

N = 3
MODES = list(AutoresetMode)
RANDOMIZE = {"payload": [0.9, 1.5], "reference": ["circle", "random_spline"]}

#: (id, kwargs, steps): short episodes, and rows that end at different steps
CASES = [
    ("nh_envs/Tracking-v0", {"duration": 0.6, "max_error": 0.15}, 70),
    (
        "nh_envs/Tracking-v0",
        {
            "duration": 0.4,
            "max_error": 0.15,
            "noise": {"pose": 0.01, "wheel_speeds": 0.1},
            "observation": "measurement",
        },
        50,
    ),
    ("nh_envs/PathFollowing-v0", {"duration": 0.3}, 40),
    ("nh_envs/Parking-v0", {"duration": 0.2}, 30),
    ("nh_envs/ParkingObstacles-v0", {"duration": 0.2}, 25),  # pymunk: the collision info
    ("nh_envs/SlipLemniscate2021-v0", {"duration": 0.3}, 35),  # the flexible plant
    # randomize=: the native env's looped mode (one single env per robot)
    ("nh_envs/Tracking-v0", {"duration": 0.4, "max_error": 0.25, "randomize": RANDOMIZE}, 50),
]
IDS = [f"{c[0].split('/')[1]}-{i}" for i, c in enumerate(CASES)]


def _pair(env_id: str, kw: dict[str, Any], mode: AutoresetMode) -> tuple[Any, SyncVectorEnv]:
    native = gym.make_vec(
        env_id, num_envs=N, vectorization_mode="vector_entry_point", autoreset_mode=mode, **kw
    )
    sync = SyncVectorEnv([partial(gym.make, env_id, **kw) for _ in range(N)], autoreset_mode=mode)
    return native, sync


def _same_value(a: Any, b: Any, where: str) -> None:
    """One row's value of a native info (``a``) and of SyncVectorEnv's (``b``: the single env's
    value, a tuple where the single env reports one)."""
    if isinstance(b, np.ndarray) and b.dtype == np.float32:
        np.testing.assert_array_equal(a, b, err_msg=where)
    elif isinstance(b, (bool, np.bool_)) or np.asarray(b).dtype == bool:
        assert bool(a) == bool(b), where
    else:
        np.testing.assert_allclose(
            np.asarray(a, dtype=float),
            np.asarray(b, dtype=float),
            rtol=1e-12,
            atol=1e-12,
            err_msg=where,
        )


def _same_info(a: Mapping[str, Any], b: Mapping[str, Any], where: str = "info") -> None:
    """The same keys (masks included) and, where a mask is set, the same values."""
    assert set(a) == set(b), f"{where}: keys {sorted(set(a) ^ set(b))} differ"
    for key, bv in b.items():
        if key.startswith("_"):
            np.testing.assert_array_equal(a[key], bv, err_msg=f"{where}[{key!r}]")
            continue
        if isinstance(bv, Mapping):
            _same_info(a[key], bv, f"{where}[{key!r}]")
            continue
        for i in np.flatnonzero(b[f"_{key}"]).tolist():
            if key == "final_obs":  # an observation: bit for bit
                np.testing.assert_array_equal(a[key][i], bv[i], err_msg=f"{where}[final_obs][{i}]")
            else:
                _same_value(a[key][i], bv[i], f"{where}[{key!r}][{i}]")


def _same_step(out_a: tuple[Any, ...], out_b: tuple[Any, ...], where: str) -> None:
    oa, ra, ta, tra, ia = out_a
    ob, rb, tb, trb, ib = out_b
    np.testing.assert_array_equal(oa, ob, err_msg=f"{where}: observations")
    np.testing.assert_allclose(ra, rb, rtol=0.0, atol=1e-12, err_msg=f"{where}: rewards")
    np.testing.assert_array_equal(ta, tb, err_msg=f"{where}: terminated")
    np.testing.assert_array_equal(tra, trb, err_msg=f"{where}: truncated")
    _same_info(ia, ib, f"{where}: info")


@pytest.mark.parametrize("mode", MODES, ids=[m.name for m in MODES])
@pytest.mark.parametrize("env_id, kw, steps", CASES, ids=IDS)
def test_native_vector_env_equals_sync_vector_env(env_id, kw, steps, mode):
    native, sync = _pair(env_id, kw, mode)
    assert native.unwrapped.autoreset_mode is mode
    assert native.metadata["autoreset_mode"] is mode
    oa, ia = native.reset(seed=5)
    ob, ib = sync.reset(seed=5)
    np.testing.assert_array_equal(oa, ob)
    _same_info(ia, ib, "reset info")
    rng = np.random.default_rng(1)
    ends: set[int] = set()  # the steps at which some row ended
    for t in range(steps):
        if t == 7:  # a masked reset of one row, seeded (seed + row, as SyncVectorEnv)
            mask = np.array([False, True, False])
            oa, ia = native.reset(seed=100, options={"reset_mask": mask})
            ob, ib = sync.reset(seed=100, options={"reset_mask": mask.copy()})
            np.testing.assert_array_equal(oa, ob)
            _same_info(ia, ib, f"masked reset at step {t}")
        act = rng.uniform(-1.0, 1.0, (N, 2)).astype(np.float32)
        out_a, out_b = native.step(act), sync.step(act)
        _same_step(out_a, out_b, f"{mode.name} step {t}")
        done = out_b[2] | out_b[3]
        if done.any():
            ends.add(t)
            if mode is AutoresetMode.SAME_STEP:
                assert out_a[4]["_final_obs"].tolist() == done.tolist()
            if mode is AutoresetMode.DISABLED:  # the caller resets the rows that ended
                oa, ia = native.reset(options={"reset_mask": done})
                ob, ib = sync.reset(options={"reset_mask": done.copy()})
                np.testing.assert_array_equal(oa, ob)
                _same_info(ia, ib, f"reset of {np.flatnonzero(done).tolist()} at step {t}")
    assert len(ends) >= 2, "the rollout must cross episode ends"
    native.close()
    sync.close()


def test_rows_end_at_different_steps():
    """The first case really has rows that end at different steps (what the test above needs
    to be a test of the per-row resets)."""
    env_id, kw, steps = CASES[0]
    native, _ = _pair(env_id, kw, AutoresetMode.SAME_STEP)
    native.reset(seed=5)
    rng = np.random.default_rng(1)
    patterns = set()
    for _ in range(steps):
        _, _, te, tr, _ = native.step(rng.uniform(-1.0, 1.0, (N, 2)).astype(np.float32))
        if (te | tr).any():
            patterns.add(tuple((te | tr).tolist()))
    assert any(0 < sum(p) < N for p in patterns), patterns


@pytest.mark.parametrize(
    "given, mode",
    [
        ("same_step", AutoresetMode.SAME_STEP),
        ("SAME_STEP", AutoresetMode.SAME_STEP),
        ("SameStep", AutoresetMode.SAME_STEP),
        ("disabled", AutoresetMode.DISABLED),
        ("next_step", AutoresetMode.NEXT_STEP),
        (AutoresetMode.DISABLED, AutoresetMode.DISABLED),
    ],
)
def test_autoreset_mode_names_attribute_and_metadata(given, mode):
    venv = gym.make_vec(
        "nh_envs/Tracking-v0",
        num_envs=2,
        vectorization_mode="vector_entry_point",
        autoreset_mode=given,
    )
    assert venv.unwrapped.autoreset_mode is mode
    assert venv.metadata["autoreset_mode"] is mode
    assert venv.spec is not None and venv.spec.kwargs["autoreset_mode"] == given
    # the class's metadata is not changed (another instance keeps the default)
    other = gym.make_vec("nh_envs/Tracking-v0", num_envs=2, vectorization_mode="vector_entry_point")
    assert other.unwrapped.autoreset_mode is AutoresetMode.NEXT_STEP
    assert other.metadata["autoreset_mode"] is AutoresetMode.NEXT_STEP


def test_gymnasium_routes_autoreset_mode_as_a_plain_kwarg():
    """Gymnasium 1.4's make_vec refuses vector_kwargs in "vector_entry_point" mode and passes
    every other kwarg to the vector entry point: autoreset_mode is one of them (docs/
    compatibility.md). In "sync" mode vector_kwargs reach SyncVectorEnv."""
    with pytest.raises(gym.error.Error, match="vector_kwargs"):
        gym.make_vec(
            "nh_envs/Tracking-v0",
            num_envs=2,
            vectorization_mode="vector_entry_point",
            vector_kwargs={"autoreset_mode": AutoresetMode.SAME_STEP},
        )
    sync = gym.make_vec(
        "nh_envs/Tracking-v0",
        num_envs=2,
        vectorization_mode="sync",
        vector_kwargs={"autoreset_mode": AutoresetMode.SAME_STEP},
    )
    assert sync.autoreset_mode is AutoresetMode.SAME_STEP


def test_bad_autoreset_mode_and_reset_mask_raise_clearly():
    make = partial(
        gym.make_vec, "nh_envs/Tracking-v0", num_envs=2, vectorization_mode="vector_entry_point"
    )
    with pytest.raises(ValueError, match="autoreset_mode 'samestep'.*same_step"):
        make(autoreset_mode="samestep")
    with pytest.raises(TypeError, match="autoreset_mode must be"):
        make(autoreset_mode=1)
    venv = make(autoreset_mode="disabled")
    with pytest.raises(RuntimeError, match="reset"):
        venv.reset(options={"reset_mask": np.array([True, False])})  # before any reset()
    venv.reset(seed=0)
    for bad, exc, match in [
        ([True, False], TypeError, "numpy array"),
        (np.array([True, False, True]), ValueError, r"shape \(2,\)"),
        (np.array([1, 0]), TypeError, "dtype bool"),
        (np.array([False, False]), ValueError, "at least one True"),
    ]:
        with pytest.raises(exc, match=match):
            venv.reset(options={"reset_mask": bad})
    options = {"reset_mask": np.array([True, False])}
    venv.reset(options=options)
    assert "reset_mask" in options  # the caller's dict is not changed


def test_disabled_refuses_to_step_a_row_that_ended():
    venv = gym.make_vec(
        "nh_envs/Tracking-v0",
        num_envs=2,
        vectorization_mode="vector_entry_point",
        autoreset_mode="disabled",
        duration=0.06,
    )
    venv.reset(seed=0)
    a = np.zeros((2, 2), dtype=np.float32)
    for _ in range(3):
        _, _, te, tr, _ = venv.step(a)
    assert (te | tr).all()
    with pytest.raises(RuntimeError, match=r"sub-env\(s\) \[0, 1\].*reset_mask"):
        venv.step(a)
    venv.reset(options={"reset_mask": np.array([True, False])})
    with pytest.raises(RuntimeError, match=r"sub-env\(s\) \[1\]"):
        venv.step(a)
    venv.reset(options={"reset_mask": np.array([False, True])})
    venv.step(a)  # every row was reset: steps on


@pytest.mark.parametrize("mode", MODES, ids=[m.name for m in MODES])
def test_record_episode_statistics_reads_the_mode(mode):
    """Gymnasium's vector RecordEpisodeStatistics reads metadata["autoreset_mode"]: over the
    native env it records each episode's length and return (returns to 1e-12), counted here
    from the rollout. (Over SyncVectorEnv in DISABLED mode Gymnasium 1.4 records them wrong:
    SyncVectorEnv.reset pops options["reset_mask"] before the wrapper reads it.)"""
    from gymnasium.wrappers.vector import RecordEpisodeStatistics

    env_id, kw, steps = CASES[0]
    native = RecordEpisodeStatistics(_pair(env_id, kw, mode)[0])
    native.reset(seed=5)
    rng = np.random.default_rng(1)
    length, ret = np.zeros(N, dtype=int), np.zeros(N)
    lengths, returns = [], []
    restart = np.zeros(N, dtype=bool)  # NEXT_STEP: the row resets in this step (not counted)
    for _ in range(steps):
        _, r, te, tr, _ = native.step(rng.uniform(-1.0, 1.0, (N, 2)).astype(np.float32))
        counted = ~restart if mode is AutoresetMode.NEXT_STEP else np.ones(N, dtype=bool)
        length[counted] += 1
        ret[counted] += r[counted]
        done = te | tr
        for i in np.flatnonzero(done).tolist():
            lengths.append(int(length[i]))
            returns.append(float(ret[i]))
        length[done], ret[done] = 0, 0.0
        restart = done
        if mode is AutoresetMode.DISABLED and done.any():
            native.reset(options={"reset_mask": done})
    assert len(lengths) >= 3
    assert [int(x) for x in native.length_queue] == lengths
    np.testing.assert_allclose(native.return_queue, returns, rtol=0.0, atol=1e-12)


@pytest.mark.parametrize("mode", MODES, ids=[m.name for m in MODES])
def test_a_numerical_failure_row_as_sync_vector_env(mode):
    """Row 0 diverges under full opposite torques (the flexible plant, as in
    tests/test_failure.py) and ends flagged; the other rows stand still. The failed row's info
    holds only its errors (the masks of the rest are False), as SyncVectorEnv assembles it."""
    kw = {"plant": "flexible", "robot": "fierro_lewis", "max_error": 1e9, "duration": 6.0}
    native, sync = _pair("nh_envs/Tracking-v0", kw, mode)
    oa, ia = native.reset(seed=5)
    ob, ib = sync.reset(seed=5)
    np.testing.assert_array_equal(oa, ob)
    act = np.zeros((N, 2), dtype=np.float32)
    act[0] = (1.0, -1.0)
    failed_at = None
    for t in range(320):
        out_a, out_b = native.step(act), sync.step(act)
        _same_step(out_a, out_b, f"{mode.name} step {t}")
        if out_b[4]["numerical_failure"].any() or (
            "final_info" in out_b[4] and out_b[4]["final_info"]["numerical_failure"].any()
        ):
            failed_at = t
            break
    assert failed_at is not None, "row 0 must diverge"
    if mode is AutoresetMode.SAME_STEP:  # only row 0 ended: its final info has its errors only
        final = out_a[4]["final_info"]
        assert "measurement" not in final and final["_position_error"].tolist() == [1, 0, 0]
    else:
        info = out_a[4]
        assert info["_measurement"].tolist() == [False, True, True]
        assert info["_position_error"].all()
