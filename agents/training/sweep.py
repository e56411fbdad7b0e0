"""Hyperparameter sweeps with Ray Tune: ``nh-envs sweep SWEEP.yaml`` (:func:`run_sweep`).

The sweep file (:mod:`agents.training.sweep_config`) gives the variants and the seeds; every (variant,
seed) is a Tune trial ``v<i>_s<seed>``. A trial writes its config (the base with the variant's
values) to ``config.yaml`` in its Tune directory and calls :func:`agents.training.train` on it
(what ``nh-envs train --config config.yaml --seed S`` runs, without SB3 checkpoints), reporting
every periodic evaluation to Tune (``timesteps`` and every ``<scenario>/<metric>``, through the
``on_eval`` hook of ``train``) and at the end the final evaluation, with the agent directory as
the trial's (only) checkpoint: a trial restored with it reports it again and does not train.
ASHA (optional) stops trials on ``timesteps``.

``--out DIR`` (default ``runs/sweeps/<name>``) receives ``sweep.json`` (the resolved sweep),
``tune/`` (Tune's experiment), ``results.csv`` and ``results.md`` (one row per trial, sorted by
the metric, its last reported value: the final evaluation of a finished trial; the Markdown
adds each variant's mean over its finished seeds) and ``best/``: the agent directory of the best
finished trial, which ``agents.load`` and ``nh-envs eval --policy`` take. ``--resume``
continues an interrupted sweep with Tune's experiment restore: finished (and ASHA-stopped)
trials are kept, unfinished ones train again from the start (the same seed gives the same
model), errored ones restart. Ray Tune is imported inside the functions
(``pip install 'nh-envs[ray]'``); without an initialised Ray session Tune starts a local one.
"""

from __future__ import annotations

import csv
import json
import math
import shlex
import shutil
import sys
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .sweep_config import SweepConfig, load_sweep, trial_name

__all__ = ["SweepResult", "run_sweep", "sweep_command"]

_RAY_HINT = "pip install 'nh-envs[ray]'"


# -- the trial (runs in a Ray worker) -------------------------------------------------------------
def _flat(metrics: Mapping[str, Mapping[str, Any]]) -> dict[str, float]:
    out = {}
    for sc, row in metrics.items():
        for k, v in row.items():
            out[f"{sc}/{k}"] = math.nan if v is None else float(v)
    return out


def _trial(config: dict[str, Any], sweep: SweepConfig) -> None:
    """Tune's trainable: train trial (variant, seed) and report its evaluations."""
    import yaml
    from ray import tune

    from .trainer import train

    done = tune.get_checkpoint()
    if done is not None:  # restored after its final report: the trial had finished
        with done.as_directory() as agent:
            tune.report(_final(json.loads((Path(agent) / "card.json").read_text())))
        return
    variant, seed = int(config["variant"]), int(config["seed"])
    here = Path(tune.get_context().get_trial_dir())
    here.mkdir(parents=True, exist_ok=True)
    cfg_path = here / "config.yaml"
    cfg_path.write_text(yaml.safe_dump(sweep.trial_config(variant), sort_keys=False))
    out = here / "agent"

    total = sweep.timesteps(variant)

    def report(timesteps: int, metrics: dict[str, dict[str, float]]) -> None:
        if timesteps < total:  # at the end the final evaluation follows (ASHA stops at total)
            tune.report({**_flat(metrics), "timesteps": timesteps, "final": 0})

    train(sweep.train_args(variant, seed, cfg_path, out), on_eval=report)
    card = json.loads((out / "card.json").read_text())
    tune.report(_final(card), checkpoint=tune.Checkpoint.from_directory(str(out)))


def _final(card: Mapping[str, Any]) -> dict[str, float]:
    """The last report of a trial: the final evaluation of its card."""
    return {**_flat(card["final_eval"]), "timesteps": int(card["timesteps"]), "final": 1}


def _name_trial(trial: Any) -> str:
    return trial_name(int(trial.config["variant"]), int(trial.config["seed"]))


# -- the driver ----------------------------------------------------------------------------------
@dataclass
class SweepResult:
    """What :func:`run_sweep` returns: the trials' rows (sorted), the best one, the paths."""

    sweep: SweepConfig
    out: Path
    rows: list[dict[str, Any]]  # one per trial, best first (results.csv)
    best: dict[str, Any] | None  # the best finished trial's row (its agent in out/best)
    interrupted: bool  # some trials did not finish: rerun with resume=True

    @property
    def best_dir(self) -> Path | None:
        return self.out / "best" if self.best is not None else None


def _tune() -> Any:
    try:
        from ray import tune
    except ImportError as exc:
        raise ImportError(f"nh-envs sweep needs Ray Tune; install it with: {_RAY_HINT}") from exc
    return tune


def run_sweep(
    name_or_path: str | Path,
    out: str | Path | None = None,
    *,
    resume: bool = False,
    verbose: int = 1,
) -> SweepResult:
    """Run (or with ``resume``, continue) a sweep; write its tables and best agent (module
    docstring). Ray is initialised if it is not (a local cluster of every core)."""
    tune = _tune()
    sweep = load_sweep(name_or_path)
    root = Path(out if out is not None else Path("runs") / "sweeps" / sweep.name).resolve()
    exp = root / "tune"
    record = root / "sweep.json"
    trainable = tune.with_resources(
        tune.with_parameters(_trial, sweep=sweep), {"cpu": sweep.cpus_per_trial}
    )
    if resume and tune.Tuner.can_restore(str(exp)):
        if record.is_file() and _same(json.loads(record.read_text())) != _same(sweep.to_dict()):
            raise ValueError(
                f"{name_or_path} is not the sweep in {root} (its sweep.json differs): resume it "
                "with the same file, or give another --out"
            )
        tuner = tune.Tuner.restore(
            str(exp), trainable, resume_unfinished=True, restart_errored=True
        )
    else:
        if exp.exists() and not resume:
            raise ValueError(
                f"{root} holds a sweep: pass --resume to continue it, or another --out"
            )
        root.mkdir(parents=True, exist_ok=True)
        record.write_text(json.dumps(sweep.to_dict(), indent=2) + "\n")
        scheduler = None
        if sweep.asha is not None:
            from ray.tune.schedulers import ASHAScheduler

            scheduler = ASHAScheduler(
                time_attr="timesteps",
                max_t=sweep.timesteps(0),
                grace_period=sweep.asha.get("grace_period", 1),  # ASHA's defaults
                reduction_factor=sweep.asha.get("reduction_factor", 4),
            )
        tuner = tune.Tuner(
            trainable,
            param_space={
                "variant": tune.grid_search(list(range(len(sweep.variants)))),
                "seed": tune.grid_search(list(sweep.seeds)),
            },
            tune_config=tune.TuneConfig(
                metric=sweep.metric,
                mode=sweep.mode,
                scheduler=scheduler,
                trial_name_creator=_name_trial,
                trial_dirname_creator=_name_trial,
            ),
            run_config=tune.RunConfig(
                name="tune",
                storage_path=str(root),
                verbose=verbose,
                failure_config=tune.FailureConfig(max_failures=1),
                checkpoint_config=tune.CheckpointConfig(num_to_keep=1),
            ),
        )
    grid = tuner.fit()
    # the statuses as saved (what a restore resumes): after Ctrl-C the trials that did not end
    # are PENDING or RUNNING there; ASHA's stopped ones, like the finished ones, TERMINATED
    saved = tune.ExperimentAnalysis(str(exp)).trials
    rows = _rows(grid, sweep, {Path(t.path).name: str(t.status) for t in saved})
    best = next((r for r in rows if r["status"] == "finished" and _finite(r["metric"])), None)
    if best is not None:
        shutil.rmtree(root / "best", ignore_errors=True)
        best.pop("_checkpoint").to_directory(str(root / "best"))
    for r in rows:
        r.pop("_checkpoint", None)
    interrupted = any(r["status"] == "unfinished" for r in rows)
    res = SweepResult(sweep, root, rows, best, interrupted)
    _write_csv(res, root / "results.csv")
    _write_markdown(res, root / "results.md")
    return res


def _same(record: dict[str, Any]) -> dict[str, Any]:
    """What must not change for a sweep to resume (all but where its file lies)."""
    return {k: v for k, v in record.items() if k != "source"}


def _finite(x: Any) -> bool:
    return isinstance(x, float) and math.isfinite(x)


def _rows(grid: Any, sweep: SweepConfig, status_of: Mapping[str, str]) -> list[dict[str, Any]]:
    """One row per trial, sorted by the metric (the best first; unknown values last);
    ``status_of``: trial name -> Tune's status in the saved experiment state."""
    rows = []
    for result in grid:
        m = result.metrics or {}
        # the trial's directory is v<variant>_s<seed> (a trial that never reported has no config)
        v_part, s_part = Path(result.path).name.split("_")
        variant, seed = int(v_part[1:]), int(s_part[1:])
        if result.error is not None:
            status = "error"
        elif m.get("final") and result.checkpoint is not None:
            status = "finished"
        elif status_of.get(trial_name(variant, seed)) == "TERMINATED":
            status = "stopped"  # by ASHA
        else:
            status = "unfinished"
        value = m.get(sweep.metric)
        rows.append(
            {
                "trial": trial_name(variant, seed),
                "variant": f"v{variant}",
                "seed": seed,
                "status": status,
                **sweep.variants[variant],
                "metric": float(value) if value is not None else math.nan,
                "timesteps": int(m.get("timesteps", 0)),
                "_checkpoint": result.checkpoint if status == "finished" else None,
            }
        )
    sign = 1.0 if sweep.mode == "min" else -1.0
    rows.sort(
        key=lambda r: (
            not _finite(r["metric"]),
            sign * r["metric"] if _finite(r["metric"]) else 0.0,
            r["trial"],
        )
    )
    return rows


def _write_csv(res: SweepResult, path: Path) -> None:
    keys = list(res.sweep.search)
    cols = ["trial", "variant", "seed", "status", *keys, "metric", "timesteps"]
    with open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow([*cols[:-2], res.sweep.metric, "timesteps"])
        for r in res.rows:
            w.writerow([repr(r[c]) if isinstance(r[c], float) else r[c] for c in cols])


def _fmt(x: Any) -> str:
    if isinstance(x, float):
        return "–" if math.isnan(x) else f"{x:.4g}"
    return str(x)


def _variant_summary(res: SweepResult) -> list[tuple[str, float, int]]:
    """(variant, mean of the metric over its finished seeds, finished seeds), best first."""
    by: dict[str, list[float]] = {f"v{i}": [] for i in range(len(res.sweep.variants))}
    for r in res.rows:
        if r["status"] == "finished" and _finite(r["metric"]):
            by[r["variant"]].append(r["metric"])
    out = [(v, float(np.mean(xs)) if xs else math.nan, len(xs)) for v, xs in by.items()]
    sign = 1.0 if res.sweep.mode == "min" else -1.0
    out.sort(key=lambda t: (math.isnan(t[1]), sign * t[1] if not math.isnan(t[1]) else 0.0))
    return out


def _write_markdown(res: SweepResult, path: Path) -> None:
    sw, keys = res.sweep, list(res.sweep.search)
    lines = [
        f"# Sweep `{sw.name}`",
        "",
        f"`nh-envs sweep {shlex.quote(sw.source)}`: base config `{sw.base_file}`, env "
        f"`{sw.env}`, {len(sw.variants)} variants × seeds {list(sw.seeds)}; metric "
        f"`{sw.metric}` ({sw.mode}), the last reported value (the final evaluation of a "
        f"finished trial){'; ASHA early stopping ' + json.dumps(sw.asha) if sw.asha else ''}.",
        "",
    ]
    if res.best is not None:
        lines += [
            f"Best trial: `{res.best['trial']}` ({_fmt(res.best['metric'])}), in `best/`.",
            "",
        ]
    if res.interrupted:
        lines += ["> Interrupted: some trials did not finish; `--resume` continues the sweep.", ""]
    lines += [
        "## Variants (mean over the finished seeds)",
        "",
        "| variant | " + " | ".join(f"`{k}`" for k in keys) + f" | {sw.metric} | seeds |",
        "|---|" + "---:|" * (len(keys) + 2),
    ]
    for v, mean, n in _variant_summary(res):
        vals = sw.variants[int(v[1:])]
        cells = [_fmt(vals[k]) for k in keys]
        lines.append(f"| {v} | " + " | ".join(cells) + f" | {_fmt(mean)} | {n} |")
    lines += [
        "",
        "## Trials",
        "",
        "| trial | status | " + " | ".join(f"`{k}`" for k in keys) + f" | {sw.metric} | steps |",
        "|---|---|" + "---:|" * (len(keys) + 2),
    ]
    for r in res.rows:
        cells = [_fmt(r[k]) for k in keys]
        lines.append(
            f"| {r['trial']} | {r['status']} | " + " | ".join(cells) + f" | {_fmt(r['metric'])} "
            f"| {r['timesteps']} |"
        )
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


def sweep_command(
    config: str, *, out: str | None = None, resume: bool = False, verbose: int = 1
) -> int:
    """``nh-envs sweep``: run the sweep, print where its results are; the exit status (130 if
    it was interrupted, 1 if a trial failed)."""
    res = run_sweep(config, out, resume=resume, verbose=verbose)
    counts = {
        s: sum(1 for r in res.rows if r["status"] == s)
        for s in ("finished", "stopped", "error", "unfinished")
    }
    print(
        f"sweep {res.sweep.name}: {len(res.rows)} trials "
        f"({', '.join(f'{n} {s}' for s, n in counts.items() if n)}); "
        f"wrote {res.out / 'results.csv'}, {res.out / 'results.md'}",
        file=sys.stderr,
    )
    if res.best is not None:
        print(
            f"best: {res.best['trial']} ({res.sweep.metric} = {res.best['metric']:.4g}) -> {res.best_dir}",
            file=sys.stderr,
        )
    if res.interrupted:
        print("interrupted: rerun with --resume to finish the sweep", file=sys.stderr)
        return 130
    return 1 if counts["error"] else 0
