"""``nh-envs tune`` (nh_envs/bench/tune.py, nh_envs/bench/cli/cmd_tune.py) and the tuned
baselines (baselines/tuned/)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

import baselines
from baselines import tuned
from baselines.base import BASELINES
from nh_envs.bench import tune as tune_mod
from nh_envs.bench.cli import main
from nh_envs.evaluation import EVAL_SEED_BASE

pytest.importorskip("optuna")

_TINY = [
    "--suite", "dev", "--budget-cpu-min", "5", "--trials", "3", "--seed", "0",
    "--scenarios", "circle,payload_circle", "--max-duration", "1.5",
]  # fmt: skip


def test_tiny_budget_end_to_end(tmp_path, capsys):
    out = tmp_path / "tuned"
    assert main(["tune", "--policy", "backstepping", *_TINY, "--out", str(out)]) == 0
    doc = json.loads((out / "backstepping.json").read_text())
    card = json.loads((out / "backstepping.card.json").read_text())
    assert doc["kind"] == tuned.GAINS_FILE_KIND and doc["name"] == "backstepping_tuned"
    assert set(doc["gains"]) == {"k1", "k2", "k3", "k4"}
    baselines.BASELINES["backstepping"].Gains(**doc["gains"])  # valid gains
    assert card["n_trials"] == 3 and len(card["history"]) == 3
    assert card["history"][0]["gains"] == tuned.gains_defaults("backstepping")  # trial 0: paper
    assert doc["objective"] <= card["paper"]["value"]
    assert all(s < EVAL_SEED_BASE for s in card["tuning_seeds"])
    assert card["cpu_time_s"] >= 0 and card["budget_cpu_min"] == 5
    # the gains file is a policy: <name>_tuned
    capsys.readouterr()
    rc = main(
        [
            "eval", "--policy", str(out / "backstepping.json"), "--env", "nh_envs/Tracking-v0",
            "--env-kwargs", '{"duration": 1.0}', "--episodes", "1", "--json",
        ]
    )  # fmt: skip
    assert rc == 0
    res = json.loads(capsys.readouterr().out)
    assert res["policy"] == "backstepping_tuned"
    assert res["episodes"][0]["status"] == "ok"


def test_same_seed_same_search(tmp_path):
    """Reproducible from its seed: the same trials and values."""
    cards = []
    for k in range(2):
        out = tmp_path / f"run{k}"
        assert main(["tune", "--policy", "kinematic_pvt", *_TINY, "--out", str(out)]) == 0
        cards.append(json.loads((out / "kinematic_pvt.card.json").read_text()))
    assert cards[0]["history"] == cards[1]["history"]


def test_registered_tuned_baseline_uses_the_gains():
    name = "backstepping_tuned_test"
    try:
        cls = tuned.register_tuned("backstepping", {"k1": 12.5}, name=name)
        b = baselines.make_baseline(name, None, "pioneer_p3dx", observation_names=("x",), dt=0.02)
        assert b.gains.k1 == 12.5 and b.gains.k4 == 25.0
        b2 = cls(None, "pioneer_p3dx", observation_names=("x",), dt=0.02, k1=3.0)
        assert b2.gains.k1 == 3.0  # explicit gains win
    finally:
        BASELINES.pop(name, None)


@pytest.mark.parametrize(
    "args, needle",
    [
        (["--policy", "nope", "--budget-cpu-min", "1"], "unknown policy 'nope'"),
        (["--policy", "backstepping", "--budget-cpu-min", "0"], "--budget-cpu-min"),
        (["--policy", "backstepping", "--budget-cpu-min", "1", "--range", "k1=0:5"], "validated"),
        (["--policy", "backstepping", "--budget-cpu-min", "1", "--range", "k1=-1:5"], "k1"),
        (["--policy", "backstepping", "--budget-cpu-min", "1", "--range", "k9=1:5"], "k9"),
        (["--policy", "backstepping", "--budget-cpu-min", "1", "--range", "k1"], "NAME=LO:HI"),
        (["--policy", "slip_frenet", "--budget-cpu-min", "1"], "no search space"),
        (["--policy", "backstepping", "--budget-cpu-min", "1", "--scenarios", "zz"], "zz"),
    ],
)
def test_invalid_arguments_exit_2(tmp_path, capsys, args, needle):
    rc = main(["tune", *args, "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    lines = [s for s in err.splitlines() if s.startswith("error:")]
    assert rc == 2 and len(lines) == 1 and needle in lines[0], err
    assert not (tmp_path / "o").exists()


def test_objective_penalises_failures_and_chatter():
    ok = {"a": [{"status": "ok", "rmse_pos_ss": 1e-3, "torque_rate": 0.1}]}
    value, parts = tune_mod.objective(ok, {"a": 0.1})
    assert math.isclose(value, -3.0) and parts["penalty"] == 0.0
    failed = {"a": [{"status": "failed", "rmse_pos_ss": 1e-3, "torque_rate": 0.1}]}
    assert tune_mod.objective(failed)[0] == tune_mod.FAILED_LOG10
    chatter = {"a": [{"status": "ok", "rmse_pos_ss": 1e-3, "torque_rate": 3.0}]}
    v, p = tune_mod.objective(chatter, {"a": 0.1})  # 30x the paper rate: one decade over 3x
    assert math.isclose(p["penalty"], tune_mod.SMOOTH_PENALTY) and v > 0


def test_the_nominal_guard_charges_a_loss_to_the_paper_gains_on_a_nominal_row():
    rows = {
        "nom": [{"status": "ok", "rmse_pos_ss": 1e-3, "torque_rate": 0.1}],
        "slip": [{"status": "ok", "rmse_pos_ss": 1e-4, "torque_rate": 0.1}],
    }
    v, p = tune_mod.objective(rows, None, {"nom": -4.0})  # the paper gains had 0.1 mm there
    assert math.isclose(p["nominal"], tune_mod.NOMINAL_PENALTY)  # one decade lost
    assert math.isclose(v, -3.5 + tune_mod.NOMINAL_PENALTY)
    _, p = tune_mod.objective(rows, None, {"nom": -2.0})  # better than the paper gains: free
    assert p["nominal"] == 0.0


def test_tuning_seeds_are_below_the_evaluation_seeds():
    assert tune_mod.tuning_seeds(3) == (0, 1, 2)
    with pytest.raises(ValueError):
        tune_mod.tuning_seeds(EVAL_SEED_BASE + 1)


@pytest.mark.parametrize("law", sorted(tuned.SEARCH_SPACES))
def test_search_spaces_are_valid_and_hold_the_paper_gains(law):
    space = tuned.search_space(law)
    tuned.check_space(law, space)
    for k, v in tuned.gains_defaults(law).items():
        lo, hi = space[k]
        assert lo <= v <= hi, (law, k)


def test_every_policy_states_what_it_knows_and_what_choosing_it_cost():
    """The fairness table (docs/benchmarks.md): every installed policy has a row with every
    field stated; a tuned law has its law's knowledge and its own card's tuning budget; the
    MPCs declare theirs."""
    from nh_envs.bench.cli.cmd_bench import select_policies
    from nh_envs.bench.fairness import CLASSICAL, fairness_of, markdown_table

    specs, _ = select_policies("all")
    rows = {s.name: fairness_of(s) for s in specs}
    missing = sorted(n for n, r in rows.items() if r is None or "not stated" in repr(r))
    assert not missing, missing
    assert "not stated" not in markdown_table(specs)
    for name in ("kinematic_pi_tuned", "backstepping_tuned"):
        row, law = rows[name], CLASSICAL[name.removesuffix("_tuned")]
        assert row.nominal_model == law.nominal_model and row.feedforward == law.feedforward
        card_path = Path(tuned.SHIPPED_DIR) / f"{name.removesuffix('_tuned')}.card.json"
        card = json.loads(card_path.read_text())
        assert f"{card['cpu_time_s'] / 60:.1f} CPU-min tuning" in row.tuning
        assert f"{card['n_trials']} trials" in row.tuning and row.tuned_on.startswith("dev")
    assert "nominal rigid dynamics" in rows["nmpc"].nominal_model
    assert "disturbance" in rows["nmpc_offset_free"].nominal_model
