"""Bad inputs of the fresh audit of issue 19 are refused up front, with the argument named."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest

import nh_envs  # noqa: F401
from baselines import BASELINES, make_baseline
from nh_envs.bench.cli import main
from nh_envs.bench.suites import Scenario

TRACK = "nh_envs/Tracking-v0"
ENV_OF_TASK = {
    "tracking": (TRACK, {}),
    "path_following": ("nh_envs/PathFollowing-v0", {}),
    "parking": ("nh_envs/Parking-v0", {}),
}


@pytest.mark.parametrize("epsilon", [2.0, 1e-12, 1e300])
def test_slip_frenet_epsilon_out_of_the_plants_range_is_refused_when_built(epsilon):
    env = gym.make("nh_envs/PathFollowing-v0", observation="measurement")
    with pytest.raises(ValueError, match=r"SlipFrenetGains\.epsilon .*FlexibleParams\.epsilon"):
        make_baseline("slip_frenet", env, epsilon=epsilon)


@pytest.mark.parametrize("epsilon", [0.0, 1e-8, 3e-5, 1.0])
def test_slip_frenet_epsilon_in_range_builds_and_predicts(epsilon):
    env = gym.make("nh_envs/PathFollowing-v0", observation="measurement")
    pol = make_baseline("slip_frenet", env, epsilon=epsilon)
    obs, _ = env.reset(seed=0)
    assert np.isfinite(pol.predict(obs)[0]).all()


def test_a_negative_seed_in_a_suite_is_refused_by_the_scenario(tmp_path, capsys):
    with pytest.raises(ValueError, match=r"seeds must be integers >= 0.*\[-1\]"):
        Scenario("s", TRACK, {"duration": 1.0}, (-1,))
    suite = tmp_path / "suite.json"
    suite.write_text(json.dumps([{"name": "s", "env_id": TRACK, "seeds": [-1]}]))
    out = tmp_path / "out"
    rc = main(["bench", "--suite", str(suite), "--policies", "backstepping", "--out", str(out)])
    err = capsys.readouterr().err
    assert rc == 2 and "seeds must be integers >= 0" in err, err
    assert not out.exists()  # refused before any work


@pytest.mark.parametrize(
    "name", ["a\x00b", "a\nb", "tab\there", "a\x7fb", "a/b", "a\\b", "a:b", "a*b", "a?b", "..", ""]
)
def test_a_scenario_name_the_filesystem_cannot_take_is_refused_before_any_work(
    tmp_path, capsys, name
):
    with pytest.raises(ValueError, match="scenario name must be a non-empty file name"):
        Scenario(name, TRACK, {"duration": 1.0}, (0,))
    suite = tmp_path / "suite.json"
    suite.write_text(json.dumps([{"name": name, "env_id": TRACK, "seeds": [0]}]))
    out = tmp_path / "out"
    rc = main(["bench", "--suite", str(suite), "--policies", "backstepping", "--out", str(out)])
    err = capsys.readouterr().err
    assert rc == 2 and "scenario name" in err and len(err.strip().splitlines()) == 1, err
    assert not out.exists()  # no leaderboard.csv, run.json or episodes.jsonl


def test_scenario_names_of_the_shipped_suites_still_pass():
    from nh_envs.bench.suites import get_suite, suite_names

    for suite in suite_names():
        assert get_suite(suite)


@pytest.mark.parametrize("name", [["backstepping"], None, 3, ("backstepping",)])
def test_make_baseline_names_its_name_argument(name):
    env = gym.make(TRACK, observation="measurement")
    with pytest.raises(TypeError, match=r"make_baseline: name must be a baseline name \(a str"):
        make_baseline(name, env)


@pytest.mark.parametrize("name", sorted(BASELINES))
def test_predict_on_strings_names_the_observation(name):
    cls = BASELINES[name]
    env_id, kw = ENV_OF_TASK[cls.tasks[0]]
    env = gym.make(env_id, observation=cls.observation_mode, **kw)
    pol = make_baseline(name, env)
    n = env.observation_space.shape[0]
    for bad in (np.array(["a"] * n), np.array([object()] * n, dtype=object), ["a"] * n):
        with pytest.raises(TypeError, match=r"observation must be a real numeric array"):
            pol.predict(bad)


def test_a_card_of_an_unknown_task_is_refused_on_load(tmp_path):
    pytest.importorskip("stable_baselines3")
    import shutil

    import agents
    from agents.files.load import AgentLoadError, load

    d = tmp_path / "agent"
    shutil.copytree(agents.shipped()["ppo_tracking"], d)
    card = json.loads((d / "card.json").read_text())
    card["task"] = "flying"
    (d / "card.json").write_text(json.dumps(card))
    with pytest.raises(AgentLoadError, match=r"card\.json: unknown task 'flying'; choose one of"):
        load(d)


def test_value_from_takes_the_given_fields_then_the_sources_and_names_a_missing_one():
    import argparse
    import dataclasses

    from nh_envs.validation import value_from

    @dataclasses.dataclass(frozen=True)
    class Value:
        a: int
        b: int = 2
        c: tuple[int, ...] = dataclasses.field(default=(), init=False)

    ns = argparse.Namespace(a=1, b=5, c=(9,), extra="ignored")
    assert value_from(Value, ns) == Value(a=1, b=5)
    assert value_from(Value, ns, b=7) == Value(a=1, b=7)
    with pytest.raises(AttributeError, match=r"Value\.b is neither given nor an attribute of"):
        value_from(Value, argparse.Namespace(a=1))
