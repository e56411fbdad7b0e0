"""Agent files run no code when loaded: crafted pickles are refused, card fields are checked,
and the shipped agents (re-exported to the safe format) act exactly as before the export."""

from __future__ import annotations

import base64
import copy
import json
import os
import pickle
import shutil
import zipfile
from pathlib import Path

import numpy as np
import pytest

import nh_envs  # noqa: F401

pytest.importorskip("stable_baselines3")
pytest.importorskip("torch")
pytest.importorskip("safetensors")

import agents  # noqa: E402
from agents.files.export import export  # noqa: E402
from agents.files.legacy import UnsafeAgentWarning  # noqa: E402
from agents.files.load import AgentLoadError, load  # noqa: E402
from agents.files.safe_format import STATS_FILE, WEIGHTS_FILE, sha256  # noqa: E402
from nh_envs.bench.cli import main  # noqa: E402

#: observations -> deterministic actions of every shipped agent, computed with the
#: pickle-based files (model.zip, vecnormalize.pkl) before they were exported to the safe
#: format: per agent, 128 observations of two of its own episodes and 128 drawn around its
#: normalisation statistics (float32 observations, float32 actions)
FIXTURE = Path(__file__).resolve().parent / "data" / "shipped_agent_actions.npz"
#: tolerance of a shipped agent's action [normalised torque, in [-1, 1]] against the fixture.
#: The actions are float32 outputs of an MLP (2 hidden layers of 64 to 256 units) whose dot
#: products MKL's sgemm and torch's kernels sum in an order (SIMD width, FMA or not) that
#: depends on the CPU. Measured against the fixture (made on an AVX-512 CPU): up to 3.6e-7 on
#: an AVX2-only AMD EPYC (3 float32 ulps at 1.0), up to 8.3e-7 there with MKL_CBWR=COMPATIBLE
#: (7 ulps). 1e-5 (84 ulps at 1.0) leaves a margin of 12 over the worst measured; an export
#: that lost or changed a weight or the observation normalisation moves actions by 1e-3 or
#: more (test_exported_agent_tolerance_catches_a_changed_weight).
ACTION_ATOL = 1e-5
ENV = "nh_envs/Tracking-v0"


class Payload:
    """Unpickling this makes the directory ``marker``: the proof that a file ran code."""

    def __init__(self, marker: Path) -> None:
        self.marker = str(marker)

    def __reduce__(self):
        return (os.mkdir, (self.marker,))


def _pickled(marker: Path) -> bytes:
    return pickle.dumps(Payload(marker))


def _crafted_model_zip(path: Path, marker: Path) -> None:
    """An SB3-style model.zip whose ``data`` (cloudpickled objects) and ``policy.pth``
    entries hold the payload."""
    serialized = base64.b64encode(_pickled(marker)).decode()
    data = {
        "policy_class": {":type:": "<class 'abc.ABCMeta'>", ":serialized:": serialized},
        "observation_space": {":type:": "<class 'Box'>", ":serialized:": serialized},
    }
    with zipfile.ZipFile(path, "w") as zf:
        zf.writestr("data", json.dumps(data))
        zf.writestr("policy.pth", _pickled(marker))
        zf.writestr("pytorch_variables.pth", _pickled(marker))
        zf.writestr("_stable_baselines3_version", "2.9.2")


def _legacy_card(**over) -> dict:
    card = {
        "format": 1,
        "name": "crafted",
        "algo": "ppo",
        "env_id": ENV,
        "task": "tracking",
        "residual": None,
        "normalize": {"enabled": True, "norm_obs": True},
    }
    card.update(over)
    return card


def _crafted_legacy_dir(root: Path, marker: Path, card: bool = True) -> Path:
    d = root / "crafted"
    d.mkdir()
    _crafted_model_zip(d / "model.zip", marker)
    (d / "vecnormalize.pkl").write_bytes(_pickled(marker))
    if card:
        (d / "card.json").write_text(json.dumps(_legacy_card()))
    return d


def _safe_copy(root: Path, name: str = "ppo_tracking") -> Path:
    d = root / name
    shutil.copytree(agents.shipped()[name], d)
    return d


def _rewrite(d: Path, name: str, data: bytes) -> None:
    """Replace a data file and record its digest in the card (so only the content is bad)."""
    (d / name).write_bytes(data)
    card = json.loads((d / "card.json").read_text())
    card["files"][name] = sha256(data)
    (d / "card.json").write_text(json.dumps(card))


def test_crafted_pickles_run_no_code_through_agents_load(tmp_path):
    marker = tmp_path / "PWNED"
    d = _crafted_legacy_dir(tmp_path, marker)
    attempts = [d, d / "model.zip", d / "vecnormalize.pkl", d / "card.json"]
    (tmp_path / "bare").mkdir()
    bare = _crafted_legacy_dir(tmp_path / "bare", marker, card=False)  # no card.json
    attempts += [bare, bare / "model.zip"]
    stray = tmp_path / "policy.pkl"
    stray.write_bytes(_pickled(marker))
    attempts.append(stray)
    for path in attempts:
        with pytest.raises(AgentLoadError, match="arbitrary code execution") as err:
            load(path)
        msg = str(err.value)
        assert "pickle-based" in msg and "nh-envs export" in msg
        assert ("trust_pickle" in msg) == (path not in (bare, bare / "model.zip")), msg
        assert not marker.exists(), path
    # the agents plug-in (what nh-envs eval resolves a path with) refuses the same way
    from agents.plugin import plugin

    for path in attempts:
        with pytest.raises(AgentLoadError, match="arbitrary code execution"):
            plugin.load(str(path))
    assert not marker.exists()


def test_crafted_files_in_the_safe_format_run_no_code(tmp_path):
    marker = tmp_path / "PWNED"
    d = _safe_copy(tmp_path)
    good_card = (d / "card.json").read_text()
    # pickles beside a safe card are never opened
    _crafted_model_zip(d / "model.zip", marker)
    (d / "vecnormalize.pkl").write_bytes(_pickled(marker))
    assert load(d).card["format"] == 2
    assert not marker.exists()
    # an .npz with an object (pickled) array
    buf = tmp_path / "evil.npz"
    np.savez(
        buf,
        mean=np.array([Payload(marker)], dtype=object),
        var=np.ones(18),
        count=np.float64(1),
        clip_obs=np.float64(10),
        epsilon=np.float64(1e-8),
    )
    _rewrite(d, STATS_FILE, buf.read_bytes())
    with pytest.raises(AgentLoadError, match=r"obs_normalization\.npz: corrupt.*pickle"):
        load(d)
    assert not marker.exists()
    # a pickle in place of the statistics or of the weights
    _rewrite(d, STATS_FILE, _pickled(marker))
    with pytest.raises(AgentLoadError, match=r"obs_normalization\.npz: corrupt"):
        load(d)
    (d / "card.json").write_text(good_card)
    _rewrite(d, WEIGHTS_FILE, _pickled(marker))
    with pytest.raises(AgentLoadError, match=r"model\.safetensors: corrupt"):
        load(d)
    assert not marker.exists()
    # a tampered file whose digest the card does not record
    (d / "card.json").write_text(good_card)
    (d / STATS_FILE).write_bytes(_pickled(marker))
    with pytest.raises(AgentLoadError, match="sha256"):
        load(d)
    assert not marker.exists()


def test_crafted_agent_runs_no_code_through_eval_and_play(tmp_path, capsys):
    marker = tmp_path / "PWNED"
    d = _crafted_legacy_dir(tmp_path, marker)
    for argv in (
        ["eval", "--policy", str(d), "--env", ENV, "--episodes", "1"],
        ["eval", "--policy", str(d / "vecnormalize.pkl"), "--env", ENV, "--episodes", "1"],
        ["play", "--policy", str(d), "--env", ENV, "--video", str(tmp_path / "x.gif")],
    ):
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert "arbitrary code execution" in err and "--trust-pickle" in err, err
        assert not marker.exists(), argv


def test_trust_pickle_loads_the_crafted_file_and_so_runs_its_payload(tmp_path, capsys):
    marker = tmp_path / "PWNED"
    d = _crafted_legacy_dir(tmp_path, marker)
    with pytest.warns(UnsafeAgentWarning, match="arbitrary code execution"):
        with pytest.raises(AgentLoadError, match="corrupt"):  # not a real model, after all
            load(d, trust_pickle=True)
    assert marker.exists()  # what trust_pickle risks: the file's code ran
    marker.rmdir()
    with pytest.warns(UnsafeAgentWarning):
        rc = main(["eval", "--policy", str(d), "--env", ENV, "--episodes", "1", "--trust-pickle"])
    assert rc == 2 and marker.exists()
    capsys.readouterr()


def _legacy_agent(root: Path, card: bool = True) -> tuple[Path, object]:
    """A real pickle-based agent directory (as nh-envs train wrote before the safe format)."""
    import gymnasium as gym
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    kw = {"duration": 0.5, "reference": "circle"}
    venv = VecNormalize(DummyVecEnv([lambda: gym.make(ENV, **kw)]))
    model = PPO("MlpPolicy", venv, n_steps=32, batch_size=32, n_epochs=1, seed=0, device="cpu")
    model.learn(64)
    d = root / "legacy"
    d.mkdir()
    model.save(str(d / "model.zip"))
    venv.save(str(d / "vecnormalize.pkl"))
    if card:
        (d / "card.json").write_text(json.dumps(_legacy_card(name="legacy")))
    return d, (model, venv)


def test_the_legacy_format_loads_with_trust_pickle_and_exports(tmp_path, capsys):
    d, (model, venv) = _legacy_agent(tmp_path)
    obs = np.random.default_rng(3).standard_normal((64, 18))
    expected = model.predict(venv.normalize_obs(obs), deterministic=True)[0]
    with pytest.raises(AgentLoadError, match="pickle-based"):
        load(d)
    with pytest.warns(UnsafeAgentWarning, match="arbitrary code execution"):
        old = load(d, trust_pickle=True)
    np.testing.assert_array_equal(old.predict(obs)[0], expected)
    # nh-envs eval --trust-pickle runs it
    with pytest.warns(UnsafeAgentWarning):
        rc = main(["eval", "--policy", str(d), "--env", ENV, "--episodes", "1", "--trust-pickle"])
    assert rc == 0, capsys.readouterr().err
    # nh-envs export: the safe agent acts exactly as the original
    out = tmp_path / "safe"
    assert main(["export", str(d), "--out", str(out)]) == 0
    assert "safe format" in capsys.readouterr().out
    assert sorted(p.name for p in out.iterdir()) == ["card.json", WEIGHTS_FILE, STATS_FILE]
    new = load(out)
    np.testing.assert_array_equal(new.predict(obs)[0], expected)
    card = json.loads((out / "card.json").read_text())
    assert card["format"] == 2 and card["exported"]["from"] == ["model.zip", "vecnormalize.pkl"]
    assert card["policy"]["class"] == "ActorCriticPolicy"
    assert main(["export", str(d), "--out", str(out)]) == 2  # no overwrite without --overwrite
    assert "--overwrite" in capsys.readouterr().err
    assert main(["export", str(d), "--out", str(out), "--overwrite"]) == 0
    # without a card, export needs the env
    (d / "card.json").unlink()
    assert main(["export", str(d), "--out", str(tmp_path / "nocard")]) == 2
    assert "--env" in capsys.readouterr().err
    export(d, tmp_path / "nocard", env_id=ENV)
    bare = load(tmp_path / "nocard")
    assert bare.card["algo"] == "ppo" and bare.tasks == ("tracking",)
    np.testing.assert_array_equal(bare.predict(obs)[0], expected)
    assert "ARBITRARY CODE EXECUTION" in _help(["eval", "--help"], capsys)
    assert "UNPICKLES SRC" in _help(["export", "--help"], capsys)


def _help(argv: list[str], capsys) -> str:
    assert main(argv) == 0
    return " ".join(capsys.readouterr().out.split())


@pytest.mark.parametrize(
    ("field", "value", "match"),
    [
        ("versions", "2.9.2", r"versions must be a dict"),
        ("versions", {"torch": 2}, r"versions\['torch'\] must be a version string"),
        ("normalize", "yes", r"normalize must be a bool or a dict"),
        ("normalize", {"norm_obs": "yes"}, r"normalize\.norm_obs must be a bool"),
        ("normalize", {"clip_obs": -1.0}, r"normalize\.clip_obs must be > 0"),
        ("normalize", {"norm": True}, r"normalize got unknown key"),
        ("algo", "a2c", r"unknown algo 'a2c'"),
        ("algo", 3, r"algo must be one of"),
        ("task", 1, r"task must be a string"),
        ("env_id", "", r"env_id must be a non-empty string"),
        ("name", ["x"], r"name must be a string"),
        ("seed", -1, r"seed must be an integer >= 0"),
        ("seed", True, r"seed must be an integer"),
        ("timesteps", 1.5, r"timesteps must be an integer"),
        ("residual", "backstepping", r"residual must be a dict"),
        ("residual", {"baseline": "backstepping", "scale": "0.3"}, r"residual\.scale"),
        ("residual", {"scale": 0.3}, r"residual needs a 'baseline'"),
        ("env_kwargs", [1], r"env_kwargs must be a JSON object"),
        ("eval_seeds", [1], r"eval_seeds must be \[first, last\]"),
        ("files", {WEIGHTS_FILE: "abc"}, r"files\['model\.safetensors'\] must be a sha256"),
        ("policy", [], r"policy must be a JSON object"),
        ("format", True, r"card format True"),
        ("format", "2", r"card format '2'"),
    ],
)
def test_card_fields_are_checked_and_named(tmp_path, field, value, match):
    d = _safe_copy(tmp_path)
    card = json.loads((d / "card.json").read_text())
    card[field] = value
    (d / "card.json").write_text(json.dumps(card))
    with pytest.raises(AgentLoadError, match=r"card\.json: .*" + match):
        load(d)


@pytest.mark.parametrize(
    ("path", "value", "match"),
    [
        (("class",), "SACPolicy", r"policy\.class"),
        (("kwargs", "net_arch"), "big", r"policy\.kwargs\.net_arch must be a list"),
        (("kwargs", "net_arch"), [128, 0], r"policy\.kwargs\.net_arch\[1\] must be"),
        (("kwargs", "activation_fn"), "os.system", r"policy\.kwargs\.activation_fn"),
        (("kwargs", "optimizer_class"), "pickle.loads", r"policy\.kwargs\.optimizer_class"),
        (("kwargs", "features_extractor_class"), "Evil", r"features_extractor_class"),
        (("kwargs", "use_sde"), "no", r"policy\.kwargs\.use_sde must be a bool"),
        (("kwargs", "log_std_init"), "-0.5", r"policy\.kwargs\.log_std_init must be a real"),
        (("kwargs", "evil"), 1, r"policy\.kwargs got unknown key\(s\) \['evil'\]"),
        (("observation_space", "dtype"), "object", r"observation_space\.dtype"),
        (("observation_space", "shape"), [17], r"observation_space\.low must be a list of 17"),
        (("observation_space", "low"), ["x"] * 18, r"observation_space\.low\[0\]"),
        (("action_space", "type"), "Discrete", r"action_space\.type"),
    ],
)
def test_the_policy_entry_is_checked_and_named(tmp_path, path, value, match):
    d = _safe_copy(tmp_path)
    card = json.loads((d / "card.json").read_text())
    entry = card["policy"]
    for key in path[:-1]:
        entry = entry[key]
    entry[path[-1]] = value
    (d / "card.json").write_text(json.dumps(card))
    with pytest.raises(AgentLoadError, match=r"card\.json: .*" + match):
        load(d)


def test_weights_and_statistics_must_fit_the_card(tmp_path):
    d = _safe_copy(tmp_path)
    card = json.loads((d / "card.json").read_text())
    wide = copy.deepcopy(card)
    wide["policy"]["kwargs"]["net_arch"] = [64, 64]
    (d / "card.json").write_text(json.dumps(wide))
    with pytest.raises(AgentLoadError, match=r"model\.safetensors: weight .* the card's policy"):
        load(d)
    plain = copy.deepcopy(card)
    plain["normalize"] = False  # the statistics file is then not expected
    (d / "card.json").write_text(json.dumps(plain))
    with pytest.raises(AgentLoadError, match="files must list"):
        load(d)
    (d / "card.json").write_text(json.dumps(card))
    buf = tmp_path / "short.npz"
    np.savez(
        buf, mean=np.zeros(3), var=np.ones(3), count=1.0, clip_obs=10.0, epsilon=np.float64(1e-8)
    )
    _rewrite(d, STATS_FILE, buf.read_bytes())
    with pytest.raises(AgentLoadError, match=r"mean has shape \(3,\), expected \(18,\)"):
        load(d)


def test_shipped_agents_are_safe_and_act_as_before_the_export():
    ships = agents.shipped()
    assert sorted(ships) == [
        "ppo_parking",
        "ppo_tracking",
        "ppo_tracking_features",
        "residual_backstepping",
        "residual_kinematic_pi",
        "sac_tracking",
    ]
    fixture = np.load(FIXTURE, allow_pickle=False)
    for name, path in ships.items():
        assert not (path / "model.zip").exists() and not (path / "vecnormalize.pkl").exists()
        assert {WEIGHTS_FILE, STATS_FILE, "card.json"} <= {p.name for p in path.iterdir()}
        pol = load(name)
        obs = fixture[f"{name}/obs"]
        assert obs.shape[0] == 256
        got = pol.predict(obs.astype(np.float64))[0]
        # the fixture was computed on another CPU: within ACTION_ATOL, not bit for bit
        np.testing.assert_allclose(
            got, fixture[f"{name}/actions"], rtol=0, atol=ACTION_ATOL, err_msg=name
        )
        # a copy (what the evaluator runs per episode) acts the same: same code, same
        # machine, so bit for bit
        np.testing.assert_array_equal(copy.deepcopy(pol).predict(obs)[0], got, err_msg=name)


def test_exported_agent_tolerance_catches_a_changed_weight(tmp_path):
    """ACTION_ATOL is not so loose that it hides a real change: nudging one weight matrix of a
    shipped agent by 1 % moves its actions against the fixture by more than the tolerance."""
    from safetensors.numpy import load_file, save_file

    d = _safe_copy(tmp_path, "ppo_parking")
    weights = load_file(str(d / WEIGHTS_FILE))
    key = next(k for k, w in weights.items() if w.ndim == 2)
    weights[key] = (weights[key] * np.float32(1.01)).astype(weights[key].dtype)
    save_file(weights, str(tmp_path / "w.safetensors"))
    _rewrite(d, WEIGHTS_FILE, (tmp_path / "w.safetensors").read_bytes())
    fixture = np.load(FIXTURE, allow_pickle=False)
    got = load(d).predict(fixture["ppo_parking/obs"].astype(np.float64))[0]
    assert np.abs(got - fixture["ppo_parking/actions"]).max() > 100 * ACTION_ATOL
