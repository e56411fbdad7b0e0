"""Contract of every registered baseline: SB3's ``evaluate_policy`` runs it on one env and on a
batch of envs, its tracking error is bounded, and the registry / construction errors are clear.

A new tracking baseline must add its row to :data:`THRESHOLDS` (the test fails otherwise).
"""

from __future__ import annotations

import dataclasses

import gymnasium as gym
import numpy as np
import pytest

import baselines
import nh_envs  # noqa: F401  (registers the ids)
from baselines.base import BASELINES, Baseline, NotApplicableError, register_baseline
from baselines.kanayama import KanayamaGains
from nh_envs.validation import InvalidTypeError

sb3_eval = pytest.importorskip("stable_baselines3.common.evaluation")
sb3_vec = pytest.importorskip("stable_baselines3.common.vec_env")

#: one lap of nh_envs/Tracking-v0 (lemniscate, scale 1 m, period 30 s, peak 0.3 m/s) with the
#: fierro_lewis robot (a robot every paper controller can drive): bound on the largest position
#: error over the second half of the lap (15-30 s, after the start transient) [m]. Measured at
#: seeds 0, 1, 2 (worst of three), then about 3× margin:
THRESHOLDS: dict[str, float] = {
    # measured 1.8e-4 m (exact model: the error converges)
    "backstepping": 1e-3,
    # measured 1.7e-2 m: Dong & Xu (2001) need liminf |ω_r| > 0 (Theorem 1), the lemniscate's
    # ω_r crosses 0, and their model ignores fierro_lewis's com offset (gyroscopic terms)
    "dong_xu_adaptive": 5e-2,
    # measured 6.7e-4 m (exact geometry here: it equals kinematic_pi, the EKF stays at nominal)
    "ekf_kanayama": 2e-3,
    # measured 6.7e-4 m (the wheel PI lags the curvature changes a little)
    "kinematic_pi": 2e-3,
    # measured 0.26 m: never recovers from ν(0) = 0 ≠ ν_c(0) (Fierro & Lewis (1997), §5.3), yet
    # stays bounded
    "kinematic_pvt": 0.6,
    # measured 5.0e-3 m (the network keeps learning the varying M̄ ν̇_c along the lemniscate)
    "nn_backstepping": 1.5e-2,
    # measured 3.1e-6 m at seed 0 (the nominal model is the plant's); a 30x margin
    "nmpc": 1e-4,
    "nmpc_offset_free": 1e-4,
}


def _threshold(name: str) -> float:
    """A tuned law (``<law>_tuned``, baselines/tuned/) is held to its law's bound."""
    return THRESHOLDS.get(name, THRESHOLDS.get(getattr(BASELINES[name], "tuned_from", ""), 0.0))


TRACKING_ID = "nh_envs/Tracking-v0"
TRACKING_KW = {"robot": "fierro_lewis", "observation": "measurement"}


#: an env per task for the contract tests (a robot every baseline of that task can drive;
#: path following: the default pioneer_p3dx, which has the look-ahead that the controller of
#: LAJD (2021) needs)
TASK_ENVS: dict[str, tuple[str, dict]] = {
    "tracking": (TRACKING_ID, TRACKING_KW),
    "parking": ("nh_envs/FierroLewis1997Parking-v0", {"observation": "measurement"}),
    "path_following": ("nh_envs/PathFollowing-v0", {"observation": "measurement"}),
}


def _tracking_env() -> gym.Env:
    return gym.make(TRACKING_ID, **TRACKING_KW)


@pytest.mark.parametrize("n_envs", [1, 2])
@pytest.mark.parametrize("name", sorted(BASELINES))
def test_tracking_baseline_completes_a_lemniscate(name, n_envs):
    cls = BASELINES[name]
    if "tracking" not in cls.tasks:
        pytest.skip(f"{name} does not run the tracking task (tasks={cls.tasks})")
    assert _threshold(name) > 0, f"add a THRESHOLDS row for the tracking baseline {name!r}"
    if n_envs == 1:
        env = _tracking_env()
        env.reset(seed=0)  # seeds the env; evaluate_policy's reset continues its generator
        policy = baselines.make_baseline(name, env)
        venv = env
    else:
        venv = sb3_vec.DummyVecEnv([_tracking_env for _ in range(n_envs)])
        venv.seed(0)
        policy = baselines.make_baseline(name, venv)
    errors: dict[int, list[float]] = {i: [] for i in range(n_envs)}

    def record(loc, _glob):
        errors[loc["i"]].append(loc["info"]["position_error"])

    rewards, lengths = sb3_eval.evaluate_policy(
        policy,
        venv,
        n_eval_episodes=n_envs,
        return_episode_rewards=True,
        callback=record,
        warn=False,
    )
    steps = int(round(30.0 / 0.02))
    assert list(lengths) == [steps] * n_envs, f"{name}: an episode ended early: {lengths}"
    for i, e in errors.items():
        worst = max(e[len(e) // 2 :])
        assert np.isfinite(worst)
        assert worst < _threshold(name), f"{name} env {i}: {worst:.3g} m"
    assert all(np.isfinite(rewards))


def test_make_baseline_unknown_name_and_gain():
    env = _tracking_env()
    with pytest.raises(ValueError, match="unknown baseline 'nope'"):
        baselines.make_baseline("nope", env)
    with pytest.raises(TypeError, match=r"unknown gain\(s\) \['k9'\]"):
        baselines.make_baseline("backstepping", env, k9=1.0)
    with pytest.raises(ValueError, match="k1 must be (a finite number )?> 0"):
        baselines.make_baseline("backstepping", env, k1=-1.0)
    with pytest.raises(ValueError, match="variant"):
        baselines.make_baseline(
            "fierro_stabilization",
            gym.make("nh_envs/FierroLewis1997Parking-v0", observation="measurement"),
            variant="pid",
        )


@pytest.mark.parametrize("bad", ["x", "1.0", None, True, complex(1, 0)])
@pytest.mark.parametrize("name", sorted(BASELINES))
def test_gains_are_real_numbers(name, bad):
    """A gain that is not a real number is refused when the gains are built, naming the field."""
    gains = BASELINES[name].Gains
    # k1 where the law has it (the Kanayama family), else the first real-valued gain (nmpc: T)
    field = next(
        f.name
        for f in dataclasses.fields(gains)
        if f.name == "k1" or (f.type in ("float", float) and "k1" not in gains.__dataclass_fields__)
    )
    with pytest.raises(InvalidTypeError, match=rf"{gains.__name__}\.{field} must be a real number"):
        gains(**{field: bad})


def test_make_baseline_refuses_a_non_real_gain_at_construction():
    env = _tracking_env()
    with pytest.raises(InvalidTypeError, match=r"BacksteppingGains\.k1 must be a real number"):
        baselines.make_baseline("backstepping", env, k1="x")
    with pytest.raises(InvalidTypeError, match=r"WheelPIGains\.kp must be a real number"):
        baselines.make_baseline("kinematic_pi", env, kp="5")
    # the optional gains stay optional (None: derived from the nominal robot)
    assert baselines.make_baseline("kinematic_pi", env, kp=None, ki=None).gains.kp is None


def test_kanayama_gains_are_shared():
    """Every law built on Kanayama's takes ``k1, k2, k3`` from one base, with the paper's
    defaults (Fierro & Lewis (1997), §5.2)."""
    on_kanayama = [
        n
        for n, c in BASELINES.items()
        if issubclass(c.Gains, KanayamaGains) and not n.endswith("_tuned")
    ]
    for n in BASELINES:  # a tuned law is its law with other gains: the same gains dataclass
        if n.endswith("_tuned"):
            assert BASELINES[n].Gains is BASELINES[n.removesuffix("_tuned")].Gains, n
    assert sorted(on_kanayama) == [
        "backstepping", "ekf_kanayama", "fierro_stabilization", "kinematic_pi", "kinematic_pvt",
        "nn_backstepping",
    ]  # fmt: skip
    for name in on_kanayama:
        g = BASELINES[name].Gains()
        assert (g.k1, g.k2, g.k3) == (10.0, 5.0, 4.0), name


@pytest.mark.parametrize("name", sorted(BASELINES))
def test_task_observation_is_refused_with_the_fix(name):
    env_id, kw = TASK_ENVS[BASELINES[name].tasks[0]]
    env = gym.make(env_id, **{**kw, "observation": "task"})
    with pytest.raises(NotApplicableError, match="observation='measurement'"):
        baselines.make_baseline(name, env)


def test_wrong_task_is_refused():
    with pytest.raises(NotApplicableError, match="parking"):
        baselines.make_baseline("fierro_stabilization", _tracking_env())
    parking = gym.make("nh_envs/Parking-v0", observation="measurement")
    with pytest.raises(NotApplicableError, match="tracking"):
        baselines.make_baseline("backstepping", parking)


def test_oracle_mode():
    env = gym.make("nh_envs/FierroLewis1997Line-v0", observation="measurement")
    oracle = baselines.make_baseline("backstepping", env, oracle=True)
    assert oracle.nominal == env.unwrapped.true_robot  # friction known
    assert baselines.make_baseline("backstepping", env).nominal == env.unwrapped.nominal_robot
    with pytest.raises(TypeError, match="no oracle mode"):
        baselines.make_baseline("nn_backstepping", env, oracle=True)


def test_registry_refuses_a_duplicate_name():
    before = dict(BASELINES)
    with pytest.raises(ValueError, match="'backstepping' is already registered"):

        @register_baseline("backstepping")
        class Again(Baseline):
            pass

    assert BASELINES == before


def _observations(env_id: str, kw: dict, n_steps: int) -> list[np.ndarray]:
    """Batched (2-env) measurement observations of a short open-loop run."""
    venv = sb3_vec.DummyVecEnv([lambda: gym.make(env_id, **kw)] * 2)
    venv.seed(3)
    obs = [venv.reset()]
    for k in range(n_steps):
        a = np.array([[2e-3, 1e-3], [1e-3, -2e-3]], dtype=np.float32) * (1 + k % 3)
        obs.append(venv.step(a)[0])
    return obs


@pytest.mark.parametrize("name", sorted(BASELINES))
def test_episode_start_resets_only_that_env(name):
    """``episode_start[i]`` resets env i's internal state (integrators, NN weights, cart) and
    leaves the other envs' state alone."""
    env_id, kw = TASK_ENVS[BASELINES[name].tasks[0]]
    obs = _observations(env_id, kw, 25)
    probe = gym.make(env_id, **kw)
    cont = baselines.make_baseline(name, probe)  # never reset
    reset = baselines.make_baseline(name, probe)  # env 0 reset at the last step
    for o in obs[:-1]:
        cont.predict(o)
        reset.predict(o)
    a_cont = cont.predict(obs[-1], episode_start=np.array([False, False]))[0]
    a_reset = reset.predict(obs[-1], episode_start=np.array([True, False]))[0]
    fresh = baselines.make_baseline(name, probe).predict(obs[-1])[0]
    # an MPC's action is an NLP solution: a warm start from another plan converges to it within
    # the solver's tolerance (NMPCGains.tol = 1e-6), so compare to 10x that; its state is the
    # warm start (and nmpc_offset_free's observer, ~0 on these nominal observations), which
    # changes the solver's path, not the solution: no history to detect
    mpc = name.startswith("nmpc")
    tol = {"rtol": 1e-5, "atol": 1e-5} if mpc else {"rtol": 1e-6, "atol": 1e-7}
    np.testing.assert_allclose(a_reset[0], fresh[0], **tol)
    np.testing.assert_allclose(a_reset[1], a_cont[1], **tol)
    if cont.initial_state(1) and not mpc:  # stateful: the history matters, so the reset was real
        assert not np.allclose(a_cont[0], fresh[0], rtol=1e-6, atol=1e-7), name
