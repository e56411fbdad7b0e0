"""The ``randomize=`` env kwarg: draws stay in their ranges, are seeded, and bad input is refused."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import nh_envs  # noqa: F401
from nh_envs.references import Circle, FigureEight, Lemniscate, RandomSpline
from nh_envs.sim.randomization import HELD_OUT_SPLINE_SEEDS, Randomization

RANGES = {
    "reference": ["random_spline", "circle", "lemniscate", "figure_eight"],
    "speed": [0.2, 0.5],
    "radius": [0.8, 2.0],
    "scale": [1.0, 2.0],
    "extent": [2.0, 3.5],
    "init_position": [0.0, 0.3],
    "init_heading": [0.0, 0.3],
    "mass": [1.0, 1.2],
    "payload": [1.0, 1.5],
    "wheel_radius": [0.9, 1.1],
    "half_track": [0.9, 1.1],
    "viscous_friction": [0.0, 0.02],
    "coulomb_friction": [0.01, 0.05],
    "disturbance": [0.5, 1.0],
}


def _draws(seed: int, n: int, **kw):
    env = gym.make("nh_envs/Tracking-v0", randomize=RANGES, **kw)
    out = []
    env.reset(seed=seed)
    for _ in range(n):
        u = env.unwrapped
        d = u.constants.disturbance
        out.append(
            (
                u.task.reference,
                u.true_robot,
                u.nominal_robot,
                u.state[:3],
                None if d is None else (d.amp.copy(), d.freq.copy()),
            )
        )
        env.reset()
    env.close()
    return out


def _mean_speed(ref, n=2000):
    t = np.linspace(0.0, ref.period, n + 1)
    x, y = ref.position(t, np)
    return float(np.sum(np.hypot(np.diff(x), np.diff(y)))) / ref.period


def test_draws_stay_within_their_ranges():
    base = nh_envs.get_robot("pioneer_p3dx")
    families = set()
    for ref, true, nominal, pose, dist in _draws(0, 40):
        families.add(type(ref))
        assert nominal == base  # controllers keep believing the preset
        m = true.mass / base.mass
        assert 1.0 * 1.0 - 1e-12 <= m <= 1.2 * 1.5 + 1e-12
        assert 1.0 - 1e-12 <= true.inertia / base.inertia <= 1.5 + 1e-12
        assert 0.9 - 1e-12 <= true.wheel_radius / base.wheel_radius <= 1.1 + 1e-12
        assert 0.9 - 1e-12 <= true.half_track / base.half_track <= 1.1 + 1e-12
        assert 0.0 <= true.viscous_friction <= 0.02
        assert 0.01 <= true.coulomb_friction <= 0.05
        assert 0.2 - 1e-3 <= _mean_speed(ref) <= 0.5 + 1e-3
        if isinstance(ref, Circle):
            assert 0.8 <= ref.radius <= 2.0
        if isinstance(ref, (Lemniscate, FigureEight)):
            assert 1.0 <= ref.scale <= 2.0
        if isinstance(ref, RandomSpline):
            assert ref.seed >= HELD_OUT_SPLINE_SEEDS
            assert 2.0 <= ref.extent <= 3.5
        x0, y0, th0 = (
            float(c) for c in (ref.sample(0.0).x, ref.sample(0.0).y, ref.sample(0.0).theta)
        )
        assert abs(pose[0] - x0) <= 0.3 and abs(pose[1] - y0) <= 0.3
        assert abs(math.remainder(pose[2] - th0, 2 * math.pi)) <= 0.3 + 1e-9
        assert dist is not None
        amp = dist[0].sum(axis=1)  # band-limited noise: Σ_k A_jk = k · (5 N, 0.5 N m)
        k = amp[0] / 5.0
        assert 0.5 - 1e-9 <= k <= 1.0 + 1e-9
        assert amp[1] == pytest.approx(0.5 * k)
    assert families == {RandomSpline, Circle, Lemniscate, FigureEight}


def test_draws_are_seeded():
    a, b, c = _draws(3, 6), _draws(3, 6), _draws(4, 6)
    key = [(r, t, p) for r, t, _, p, _ in a]
    assert key == [(r, t, p) for r, t, _, p, _ in b]
    assert key != [(r, t, p) for r, t, _, p, _ in c]
    for (*_, da), (*_, db) in zip(a, b):
        np.testing.assert_array_equal(da[0], db[0])
        np.testing.assert_array_equal(da[1], db[1])


def test_rollouts_are_reproducible_and_the_truth_differs_from_the_nominal():
    def run(seed):
        env = gym.make("nh_envs/Tracking-v0", randomize=RANGES)
        env.reset(seed=seed)
        xs = []
        for _ in range(30):
            _, _, term, trunc, info = env.step(np.array([0.3, 0.2]))
            xs.append(info["measurement_vector"].copy())
        return np.array(xs), env.unwrapped.true_robot, env.unwrapped.nominal_robot

    x1, t1, n1 = run(11)
    x2, _, _ = run(11)
    np.testing.assert_array_equal(x1, x2)
    assert t1 != n1


def test_unknown_keys_raise_type_error_and_bad_ranges_value_error():
    with pytest.raises(TypeError, match="unknown key.*'massss'"):
        gym.make("nh_envs/Tracking-v0", randomize={"massss": [1, 2]})
    with pytest.raises(ValueError, match="mass.*lo <= hi"):
        Randomization.from_kwarg({"mass": [2.0, 1.0]})
    with pytest.raises(ValueError, match="payload.*> 0"):
        Randomization.from_kwarg({"payload": [0.0, 1.0]})
    with pytest.raises(ValueError, match="reference"):
        Randomization.from_kwarg({"reference": ["spiral"]})
    with pytest.raises(ValueError, match="grip"):
        Randomization.from_kwarg({"grip": [0.5, 1.5]})
    with pytest.raises(ValueError, match="flexible"):
        gym.make("nh_envs/Tracking-v0", randomize={"epsilon": [1e-4, 1e-2]})
    with pytest.raises(ValueError, match="tracking task"):
        gym.make("nh_envs/Parking-v0", randomize={"reference": ["circle"]})
    with pytest.raises(TypeError, match="dict of ranges"):
        gym.make("nh_envs/Tracking-v0", randomize=[1, 2])


def test_the_kwarg_is_json_and_round_trips():
    r = Randomization.from_kwarg(RANGES)
    again = Randomization.from_kwarg(r.to_dict())
    assert again == r
    env = gym.make("nh_envs/Tracking-v0", randomize=RANGES)
    assert env.unwrapped.randomize == r.to_dict()


def test_parking_randomizes_the_robot_only():
    env = gym.make("nh_envs/Parking-v0", randomize={"payload": [1.2, 1.4]})
    env.reset(seed=0)
    base = nh_envs.get_robot("pioneer_p3dx")
    for _ in range(5):
        f = env.unwrapped.true_robot.mass / base.mass
        assert 1.2 <= f <= 1.4
        assert env.unwrapped.true_robot.inertia / base.inertia == pytest.approx(f)
        env.reset()


def test_flexible_plant_options_are_drawn_log_uniformly_and_the_plant_is_rebuilt():
    env = gym.make(
        "nh_envs/Tracking-v0",
        randomize={"plant": ["rigid", "flexible"], "epsilon": [1e-4, 1e-2], "grip": [0.5, 1.0]},
    )
    env.reset(seed=0)
    names, eps = set(), []
    for _ in range(30):
        u = env.unwrapped
        names.add(u.plant.name)
        if u.plant.name == "flexible":
            e, g = u.plant.config["epsilon"], u.plant.config["grip"]
            assert 1e-4 <= e <= 1e-2 and 0.5 <= g <= 1.0
            eps.append(math.log10(e))
        env.step(np.zeros(2))
        env.reset()
    assert names == {"rigid", "flexible"}
    assert min(eps) < -3.0 < max(eps)  # log-uniform on [-4, -2]: both decades are visited


@pytest.mark.parametrize(
    ("randomize", "name"),
    [
        ({"mass": [1.0, 1e10]}, "RobotParams.mass"),
        ({"viscous_friction": [0.0, 1e300]}, "RobotParams.viscous_friction"),
        ({"epsilon": [1e-100, 1e-2]}, "randomize\\['epsilon'\\]"),
        ({"grip": [1e-300, 1.0]}, "randomize\\['grip'\\]"),
        ({"speed": [0.1, 1e300], "reference": ["circle"]}, "randomize\\['speed'\\]"),
        ({"init_position": [0.0, 1e300]}, "randomize\\['init_position'\\]"),
        ({"disturbance": [0.0, 1e300]}, "randomize\\['disturbance'\\]"),
        ({"reference": 1}, "randomize\\['reference'\\]"),
        ({"plant": [1]}, "randomize\\['plant'\\]"),
    ],
)
def test_ranges_whose_draws_a_reset_would_refuse_are_refused_at_construction(randomize, name):
    kw = {"plant": "flexible"} if {"epsilon", "grip"} & set(randomize) else {}
    with pytest.raises((TypeError, ValueError), match=name):
        gym.make("nh_envs/Tracking-v0", randomize=randomize, **kw)
