"""Ship the median seed of a multi-seed training, with the spread in its card, and plot the
per-seed learning curves (mean ± range).

    python benchmarks/agent_seeds.py ship NAME RUN_DIR [RUN_DIR ...]   # -> agents/pretrained/NAME
    python benchmarks/agent_seeds.py plot NAME [NAME ...] --out curves.png
    python benchmarks/agent_seeds.py pin NAME [NAME ...]      # -> tests/data/shipped_agent_actions.npz
    python benchmarks/agent_seeds.py envelope NAME [NAME ...] # a residual card's envelope

``ship``: every RUN_DIR is one ``nh-envs train --out RUN_DIR`` run of the same config with a
different ``--seed``. The headline of a run is the mean over its evaluation scenarios of
``rmse_pos_ss`` (the leaderboard's metric); the run whose headline is the median is copied to
``agents/pretrained/NAME`` (not the best), every run is copied to
``agents/pretrained/NAME/seeds/<seed>/`` (a full safe agent directory each: ``agents.load(NAME,
seed=k)``, and the bench evaluates them all), and the top card gains

* ``seeds``: ``{seed: {scenario: {rmse_pos_ss, torque_rate, failed}}}`` of every run's
  ``final_eval`` and the ``headline`` per seed,
* ``shipped_seed``: the median seed, and ``seed_histories.json`` holds every seed's
  ``eval_history`` (what ``plot`` reads).

Every card written (top and seeds) records ``tuned_on_split: "dev"``: the split its config,
penalties and gains were chosen on (docs/benchmarks.md, "Splits": nothing is chosen on test).

``pin`` records, for each NAME, 256 observations of the shipped agent's own rollout (its card's
env, seed 0) and its deterministic actions on them in ``tests/data/shipped_agent_actions.npz``
(the other agents' entries kept): ``tests/test_safe_agents.py`` checks that the shipped files
act so.

``envelope`` adds to the card of a shipped residual agent trained before cards recorded it the
envelope of its training envs (:func:`agents.wrappers.residual.envelope_of` of the card's
``env_id`` and ``env_kwargs``, what ``nh-envs train`` now writes).

``plot`` draws, per evaluation scenario, the mean and the min-max range over seeds of
``rmse_pos_ss`` against the training steps (and the baselines' final value as a line).
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
from pathlib import Path
from typing import Any

import numpy as np

PRETRAINED = Path(__file__).resolve().parent.parent / "agents" / "pretrained"
FIXTURE = Path(__file__).resolve().parent.parent / "tests" / "data" / "shipped_agent_actions.npz"
N_PIN = 256
HEADLINE = ("rmse_pos_ss", "torque_rate", "failed")
#: the files of an agent directory that ship (the learning curve at the top only)
AGENT_FILES = ("model.safetensors", "obs_normalization.npz")
#: the split every shipped config was chosen on (docs/benchmarks.md, "Splits")
TUNED_ON = "dev"


def headline(card: dict[str, Any]) -> float:
    """Mean ``rmse_pos_ss`` over the card's evaluation scenarios [m]."""
    return float(np.mean([row["rmse_pos_ss"] for row in card["final_eval"].values()]))


def ship(name: str, runs: list[Path], dest_root: Path = PRETRAINED) -> Path:
    cards = [(r, json.loads((r / "card.json").read_text())) for r in runs]
    cards.sort(key=lambda rc: headline(rc[1]))
    median_dir, median = cards[(len(cards) - 1) // 2]
    dest = dest_root / name
    if dest.exists():
        shutil.rmtree(dest)
    dest.mkdir(parents=True)
    for f in (*AGENT_FILES, "learning_curve.png"):
        if (median_dir / f).is_file():
            shutil.copy2(median_dir / f, dest / f)
    for run, c in cards:
        sd = dest / "seeds" / str(int(c["seed"]))
        if sd.exists():
            raise SystemExit(f"two runs have seed {c['seed']}: {run} and another")
        sd.mkdir(parents=True)
        for f in AGENT_FILES:
            if (run / f).is_file():
                shutil.copy2(run / f, sd / f)
        own = {k: v for k, v in c.items() if k != "eval_history"}  # the history: top only
        own.update(name=name, tuned_on_split=TUNED_ON)
        (sd / "card.json").write_text(json.dumps(own, indent=2) + "\n")
    seeds = {}
    histories = {}
    for _, c in sorted(cards, key=lambda rc: rc[1]["seed"]):
        s = str(c["seed"])
        seeds[s] = {
            "headline_rmse_pos_ss": headline(c),
            "cpu_time_s": c.get("cpu_time_s"),
            "final_eval": {
                sc: {k: row[k] for k in HEADLINE} for sc, row in c["final_eval"].items()
            },
        }
        histories[s] = c.get("eval_history", [])
    median = dict(median)
    median["name"] = name
    median["seeds"] = seeds
    median["shipped_seed"] = median["seed"]
    median["tuned_on_split"] = TUNED_ON
    median["seed_selection"] = (
        "the median of the seeds' headline (mean rmse_pos_ss over the evaluation scenarios), "
        "not the best"
    )
    (dest / "card.json").write_text(json.dumps(median, indent=2) + "\n")
    (dest / "seed_histories.json").write_text(
        json.dumps({"baseline_eval": median.get("baseline_eval"), "seeds": histories}) + "\n"
    )
    return dest


def plot(names: list[str], out: Path, metric: str = "rmse_pos_ss") -> Path:
    """Mean ± range over seeds of ``metric`` per scenario, one row of panels per agent."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    data = [json.loads((PRETRAINED / n / "seed_histories.json").read_text()) for n in names]
    ncols = max(len(next(iter(d["seeds"].values()))[-1]["metrics"]) for d in data)
    fig, axes = plt.subplots(
        len(names), ncols, figsize=(3.2 * ncols, 2.6 * len(names)), squeeze=False
    )
    for i, (n, d) in enumerate(zip(names, data)):
        hist = list(d["seeds"].values())
        scen = list(hist[0][-1]["metrics"])
        for j, sc in enumerate(scen):
            ax = axes[i][j]
            steps = [h["timesteps"] for h in hist[0]]
            vals = np.array([[h["metrics"][sc][metric] for h in run[: len(steps)]] for run in hist])
            y = 1e3 * vals
            ax.plot(steps, y.mean(0), color="C0", label=f"{n} (mean, {len(hist)} seeds)")
            ax.fill_between(steps, y.min(0), y.max(0), color="C0", alpha=0.25, label="range")
            for k, (b, rows) in enumerate((d.get("baseline_eval") or {}).items()):
                if sc in rows:
                    ax.axhline(1e3 * rows[sc][metric], color=f"C{k + 1}", ls="--", label=b)
            ax.set_title(f"{n}: {sc}", fontsize=8)
            ax.set_yscale("log")
            ax.set_xlabel("env steps", fontsize=7)
            ax.set_ylabel(f"{metric} [mm]", fontsize=7)
            ax.tick_params(labelsize=6)
            if j == 0:
                ax.legend(fontsize=6)
        for j in range(len(scen), ncols):
            axes[i][j].axis("off")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def pin(names: list[str], fixture: Path = FIXTURE) -> Path:
    """Record the shipped agents' observations and actions (module docstring)."""
    import gymnasium as gym

    import agents

    entries = dict(np.load(fixture, allow_pickle=False)) if fixture.is_file() else {}
    for name in names:
        pol = agents.load(name)
        card = pol.card
        env = pol.wrap_env(gym.make(card["env_id"], **(card.get("env_kwargs") or {})))
        obs, _ = env.reset(seed=0)
        rows = []
        while len(rows) < N_PIN:
            rows.append(np.asarray(obs, dtype=np.float32))
            obs, _, term, trunc, _ = env.step(pol.predict(obs[None])[0][0])
            if term or trunc:
                obs, _ = env.reset()
        batch = np.stack(rows)
        entries[f"{name}/obs"] = batch
        entries[f"{name}/actions"] = pol.predict(batch.astype(np.float64))[0]
    shipped = set(agents.shipped())
    entries = {k: v for k, v in entries.items() if k.split("/")[0] in shipped}
    np.savez_compressed(fixture, **entries)
    return fixture


def envelope(names: list[str], root: Path = PRETRAINED) -> list[Path]:
    """Record the training envs' envelope in residual cards (module docstring)."""
    import nh_envs  # noqa: F401  (registers the ids)
    from agents.wrappers.residual import envelope_of

    done = []
    for name in names:
        path = root / name / "card.json"
        card = json.loads(path.read_text())
        if not card.get("residual"):
            raise SystemExit(f"{name} is not a residual agent")
        card["residual"]["envelope"] = envelope_of(card["env_id"], card.get("env_kwargs") or {})
        path.write_text(json.dumps(card, indent=2) + "\n")
        done.append(path)
    return done


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser()
    sub = p.add_subparsers(dest="cmd", required=True)
    s = sub.add_parser("ship")
    s.add_argument("name")
    s.add_argument("runs", nargs="+", type=Path)
    q = sub.add_parser("plot")
    q.add_argument("names", nargs="+")
    q.add_argument("--out", type=Path, default=Path("learning_curves.png"))
    r = sub.add_parser("pin")
    r.add_argument("names", nargs="+")
    e = sub.add_parser("envelope")
    e.add_argument("names", nargs="+")
    a = p.parse_args(argv)
    if a.cmd == "ship":
        print(ship(a.name, a.runs))
    elif a.cmd == "pin":
        print(pin(a.names))
    elif a.cmd == "envelope":
        print(*envelope(a.names), sep="\n")
    else:
        print(plot(a.names, a.out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
