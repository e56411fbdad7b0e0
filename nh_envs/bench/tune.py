"""Tuning a baseline's gains with the agents' budget: ``nh-envs tune`` (docs/controllers.md,
"Tuned gains").

Protocol
    * **Search**: Optuna's TPE sampler (Bergstra et al. 2011; Akiba et al. 2019, Optuna),
      seeded, over the law's search space (log-uniform ranges published by the baselines
      plugin, :mod:`baselines.tuned`; ``--range`` narrows them within the validated ones).
      Trial 0 is always the paper gains, so the tuned result is never worse than the paper's
      on the objective, and its torque rates set the smoothness limit.
    * **Scenarios**: the suite's rows the law can run (tracking rows; a row where the law is
      not applicable is dropped), episodes capped at ``max_duration`` seconds to fit the
      budget, on the **tuning seeds** ``0, 1, ...`` (seeds below
      :data:`nh_envs.evaluation.EVAL_SEED_BASE`, which the suites reserve for tuning and
      training: never an evaluation seed).
    * **Objective** (:func:`objective`, one function, minimised): the mean over scenarios of
      ``log10(rmse_pos_ss)`` (the headline metric, floored at 1 µm), a failed or raising
      episode counted as :data:`FAILED_LOG10`; plus the smoothness penalty
      ``SMOOTH_PENALTY × mean_s max(0, log10(torque_rate_s / (3 × paper torque_rate_s)))``;
      plus the nominal guard ``NOMINAL_PENALTY × max_n max(0, L_n − L_n(paper))`` over the
      nominal rows ``n`` (group :data:`NOMINAL_GROUP`), ``L`` the row's mean log10 error: a
      tuned law must not lose to its paper gains where the model is exact.
    * **Budget**: CPU seconds of this process (the episodes run in it, serially); a trial that
      starts within the budget finishes. ``trials`` caps the count.
    * **Reproducibility**: the sampler is seeded and every episode is deterministic, so the
      same seed gives the same trials in the same order; only how many fit in a CPU budget
      depends on the machine. The card records the count: rerunning with ``trials=n`` (and a
      budget that allows them) reproduces the search exactly.

Output (``out``): ``<name>.json`` (the gains file: law, gains, objective) and
``<name>.card.json`` (budget, CPU time, scenarios, seeds, every trial's gains and value, paper
and best value, per-scenario results of both).
"""

from __future__ import annotations

import json
import math
import os
import platform
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from ..evaluation import EVAL_SEED_BASE, Job, run_jobs
from ..validation import integer, output_dir, positive
from .policies import find_hook, resolve_policy
from .suites import SUITES, Scenario, get_suite

__all__ = [
    "FAILED_LOG10",
    "SMOOTH_PENALTY",
    "NOMINAL_GROUP",
    "NOMINAL_PENALTY",
    "RATE_FACTOR",
    "TuneConfig",
    "objective",
    "tuning_seeds",
    "tuning_scenarios",
    "tune",
]

#: log10 of the error charged to a failed (or raising) episode: as bad as 10 m
FAILED_LOG10 = 1.0
#: the floor of the error in the objective [m] (below the tracking resolution)
ERROR_FLOOR = 1e-6
#: the smoothness limit: torque_rate <= RATE_FACTOR × the paper gains' (docs/benchmarks.md)
RATE_FACTOR = 3.0
#: weight of a decade beyond the smoothness limit in the objective
SMOOTH_PENALTY = 10.0
#: the suite group of the nominal rows, where a tuned law must not lose to its paper gains
NOMINAL_GROUP = "reference"
#: weight of a decade lost to the paper gains on the worst nominal row: a constraint in effect
#: (1 % worse costs 0.43, more than most trials gain over the paper gains)
NOMINAL_PENALTY = 100.0


@dataclass(frozen=True)
class TuneConfig:
    """What ``nh-envs tune`` runs (the CLI's arguments as a value)."""

    policy: str  # the law's name (a baseline with a search space)
    suite: str = "dev"  # suite name ("dev": the default suite until a dev split exists)
    budget_cpu_min: float = 30.0  # CPU minutes of this process [min]
    seed: int = 0  # the sampler's seed
    trials: int | None = None  # at most this many trials (None: as many as the budget allows)
    n_seeds: int = 1  # tuning seeds per scenario: 0 .. n_seeds − 1
    max_duration: float | None = None  # cap on each episode's duration [s] (None: the row's)
    scenarios: tuple[str, ...] = ()  # only these rows of the suite (empty: every row)
    ranges: Mapping[str, tuple[float, float]] = field(default_factory=dict)  # --range overrides

    def __post_init__(self) -> None:
        positive("--budget-cpu-min", self.budget_cpu_min, unit="min")
        integer("--seed", self.seed, lo=0)
        if self.trials is not None:
            integer("--trials", self.trials, lo=1)
        integer("--tuning-seeds", self.n_seeds, lo=1, hi=EVAL_SEED_BASE)
        if self.max_duration is not None:
            positive("--max-duration", self.max_duration, unit="s")


def tuning_seeds(n: int) -> tuple[int, ...]:
    """The tuning seeds ``0 .. n − 1``: below :data:`EVAL_SEED_BASE`, disjoint from every
    evaluation seed."""
    return tuple(range(integer("n", n, lo=1, hi=EVAL_SEED_BASE)))


def _log_errors(results: Mapping[str, Sequence[Mapping[str, Any]]]) -> dict[str, float]:
    """scenario -> the mean over its episodes of ``log10(max(rmse_pos_ss, ERROR_FLOOR))``, a
    failed or raising episode counted as :data:`FAILED_LOG10`."""
    out = {}
    for sc, rows in results.items():
        vals = []
        for r in rows:
            err = r.get("rmse_pos_ss", math.nan)
            ok = r.get("status") == "ok" and math.isfinite(err)
            vals.append(math.log10(max(err, ERROR_FLOOR)) if ok else FAILED_LOG10)
        out[sc] = sum(vals) / len(vals)
    return out


def objective(
    results: Mapping[str, Sequence[Mapping[str, Any]]],
    paper_rates: Mapping[str, float] | None = None,
    paper_nominal: Mapping[str, float] | None = None,
) -> tuple[float, dict[str, float]]:
    """The tuning objective (module docstring) of ``results`` (scenario -> episode rows with
    ``status``, ``rmse_pos_ss``, ``torque_rate``) and its parts ``{"error", "penalty",
    "nominal"}``. ``paper_rates`` (scenario -> the paper gains' mean torque_rate) turns the
    smoothness penalty on; ``paper_nominal`` (nominal scenario -> the paper gains' mean
    log10 error, :func:`_log_errors`) the nominal guard."""
    logs = _log_errors(results)
    if not logs:
        raise ValueError("no scenario to score")
    excess = []
    for sc, rows in results.items():
        rates = [r["torque_rate"] for r in rows if math.isfinite(r.get("torque_rate", math.nan))]
        ref = None if paper_rates is None else paper_rates.get(sc)
        if ref is not None and ref > 0 and rates:
            ratio = (sum(rates) / len(rates)) / (RATE_FACTOR * ref)
            excess.append(max(0.0, math.log10(ratio)) if ratio > 0 else 0.0)
    err = sum(logs.values()) / len(logs)
    pen = SMOOTH_PENALTY * (sum(excess) / len(excess)) if excess else 0.0
    worse = [max(0.0, logs[sc] - v) for sc, v in (paper_nominal or {}).items() if sc in logs]
    nominal = NOMINAL_PENALTY * max(worse) if worse else 0.0
    return err + pen + nominal, {"error": err, "penalty": pen, "nominal": nominal}


def tuning_scenarios(cfg: TuneConfig) -> tuple[list[Scenario], str]:
    """The suite's rows for tuning (``scenarios`` filter, tracking env ids, duration cap,
    tuning seeds) and a note on which suite stands for ``dev``."""
    note = ""
    name = cfg.suite
    if name == "dev" and "dev" not in SUITES:
        name = "default"
        note = "no 'dev' split is defined yet: the default suite is the dev split"
    rows = get_suite(name)
    if cfg.scenarios:
        known = {sc.name for sc in rows}
        unknown = sorted(set(cfg.scenarios) - known)
        if unknown:
            raise ValueError(
                f"--scenarios: unknown scenario(s) {unknown} in suite {name!r}; "
                f"choose from {sorted(known)}"
            )
        rows = [sc for sc in rows if sc.name in cfg.scenarios]
    seeds = tuning_seeds(cfg.n_seeds)
    out = []
    for sc in rows:
        kw = dict(sc.env_kwargs)
        if cfg.max_duration is not None:
            kw["duration"] = min(float(kw.get("duration", cfg.max_duration)), cfg.max_duration)
        out.append(Scenario(sc.name, sc.env_id, kw, seeds, sc.group, sc.description))
    return out, note


def _hooks() -> tuple[Callable[..., Any], Callable[..., Any], Callable[..., Any]]:
    hooks = []
    for attr in ("search_space", "gains_defaults", "check_space"):
        _, hook, notes = find_hook(attr)
        if hook is None:
            why = "; ".join(notes) or "no installed policy package declares it"
            raise ImportError(f"nh-envs tune needs the baselines package ({why})")
        hooks.append(hook)
    return hooks[0], hooks[1], hooks[2]


def _require_optuna() -> Any:
    try:
        import optuna
    except ImportError as exc:
        raise ImportError(
            "nh-envs tune needs Optuna: pip install 'nh-envs[tune]'", name="optuna"
        ) from exc
    return optuna


def _evaluate(
    policy: str, gains: Mapping[str, Any], scenarios: Sequence[Scenario]
) -> dict[str, list[dict[str, Any]]]:
    """Every (scenario, tuning seed) episode of ``policy`` with ``gains`` (serial, in this
    process, errors recorded): scenario -> its episode rows (not-applicable rows dropped)."""
    spec = resolve_policy(policy, **dict(gains))
    jobs = [
        Job(sc.name, spec, sc.env_id, tuple(sorted(sc.env_kwargs.items())), s, False)
        for sc in scenarios
        for s in sc.seeds
    ]
    out: dict[str, list[dict[str, Any]]] = {}
    for ep in run_jobs(jobs, 1, errors="record"):
        if ep.status == "not_applicable":
            continue
        out.setdefault(ep.scenario, []).append(
            {"status": ep.status, **{k: float(v) for k, v in ep.metrics.items()}}
        )
    return out


def _summary(results: Mapping[str, Sequence[Mapping[str, Any]]]) -> dict[str, dict[str, Any]]:
    out = {}
    for sc, rows in results.items():
        ok = [r for r in rows if r["status"] == "ok"]
        out[sc] = {
            "rmse_pos_ss": sum(r["rmse_pos_ss"] for r in ok) / len(ok) if ok else math.nan,
            "torque_rate": sum(r["torque_rate"] for r in ok) / len(ok) if ok else math.nan,
            "failed": len(rows) - len(ok),
        }
    return out


def tune(
    cfg: TuneConfig, out: str, *, overwrite: bool = False, progress: Callable[[str], Any] = print
) -> dict[str, Any]:
    """Run the search of ``cfg`` and write ``<policy>.json`` and ``<policy>.card.json`` into
    ``out``; returns the card. Bad input raises ``ValueError`` before any episode runs."""
    space_of, defaults_of, check = _hooks()
    space = dict(space_of(cfg.policy))  # ValueError for a law without a search space
    if cfg.ranges:
        check(cfg.policy, dict(cfg.ranges))
        space.update({k: (float(lo), float(hi)) for k, (lo, hi) in cfg.ranges.items()})
    paper = defaults_of(cfg.policy)
    for k, (lo, hi) in space.items():  # the paper value must be in the space (TPE's trial 0)
        paper[k] = min(max(paper[k], lo), hi)
    scenarios, note = tuning_scenarios(cfg)
    files = [f"{cfg.policy}.json", f"{cfg.policy}.card.json"]
    output_dir(out, files, overwrite=overwrite, writer="nh-envs tune")
    optuna = _require_optuna()
    optuna.logging.set_verbosity(optuna.logging.WARNING)

    budget_s = 60.0 * cfg.budget_cpu_min
    t_start = time.process_time()
    progress(f"tune {cfg.policy}: paper gains on {len(scenarios)} scenario(s) ...")
    paper_results = _evaluate(cfg.policy, paper, scenarios)
    if not paper_results:
        raise ValueError(
            f"policy {cfg.policy!r} is not applicable to any scenario of the suite {cfg.suite!r}"
        )
    scenarios = [sc for sc in scenarios if sc.name in paper_results]
    paper_sum = _summary(paper_results)
    paper_rates = {
        sc: s["torque_rate"] for sc, s in paper_sum.items() if math.isfinite(s["torque_rate"])
    }
    nominal_rows = {sc.name for sc in scenarios if sc.group == NOMINAL_GROUP}
    paper_nominal = {sc: v for sc, v in _log_errors(paper_results).items() if sc in nominal_rows}
    paper_value, paper_parts = objective(paper_results, paper_rates, paper_nominal)

    sampler = optuna.samplers.TPESampler(seed=cfg.seed)
    study = optuna.create_study(direction="minimize", sampler=sampler)
    history: list[dict[str, Any]] = []
    best: dict[str, Any] = {"value": paper_value, "gains": paper, "results": paper_results}
    history.append({"trial": 0, "gains": paper, "value": paper_value, **paper_parts})
    study.add_trial(
        optuna.trial.create_trial(
            params=paper,
            distributions={
                k: optuna.distributions.FloatDistribution(lo, hi, log=True)
                for k, (lo, hi) in space.items()
            },
            value=paper_value,
        )
    )
    progress(f"  trial 0 (paper gains): objective {paper_value:.4f}")
    n = 1
    while time.process_time() - t_start < budget_s and (cfg.trials is None or n < cfg.trials):
        trial = study.ask()
        gains = {k: trial.suggest_float(k, lo, hi, log=True) for k, (lo, hi) in space.items()}
        results = _evaluate(cfg.policy, gains, scenarios)
        value, parts = objective(results, paper_rates, paper_nominal)
        study.tell(trial, value)
        history.append({"trial": n, "gains": gains, "value": value, **parts})
        if value < best["value"]:
            best = {"value": value, "gains": gains, "results": results}
        progress(f"  trial {n}: objective {value:.4f} (best {best['value']:.4f})")
        n += 1
    cpu_s = time.process_time() - t_start

    card = {
        "kind": "nh_envs.tune_card",
        "policy": cfg.policy,
        "tuned_name": f"{cfg.policy}_tuned",
        "suite": cfg.suite,
        "suite_note": note,
        "scenarios": [sc.to_dict() for sc in scenarios],
        "tuning_seeds": list(tuning_seeds(cfg.n_seeds)),
        "max_duration_s": cfg.max_duration,
        "sampler": {"name": "optuna.samplers.TPESampler", "seed": cfg.seed},
        "optuna_version": optuna.__version__,
        "search_space": {k: {"low": lo, "high": hi, "log": True} for k, (lo, hi) in space.items()},
        "objective": (
            "mean over scenarios of log10(max(rmse_pos_ss, 1e-6 m)), a failed episode "
            f"{FAILED_LOG10:g}; + {SMOOTH_PENALTY:g} x mean max(0, log10(torque_rate / "
            f"({RATE_FACTOR:g} x paper torque_rate))); + {NOMINAL_PENALTY:g} x max over the "
            f"nominal rows (group {NOMINAL_GROUP!r}) of max(0, mean log10 error - the paper "
            "gains')"
        ),
        "budget_cpu_min": cfg.budget_cpu_min,
        "trials_cap": cfg.trials,
        "cpu_time_s": round(cpu_s, 2),
        "n_trials": len(history),
        "machine": {"platform": platform.platform(), "cpus": os.cpu_count()},
        "paper": {"gains": paper, "value": paper_value, "per_scenario": paper_sum},
        "best": {
            "gains": best["gains"],
            "value": best["value"],
            "per_scenario": _summary(best["results"]),
        },
        "history": history,
    }
    gains_doc = {
        "kind": "nh_envs.tuned_gains",
        "policy": cfg.policy,
        "name": f"{cfg.policy}_tuned",
        "gains": best["gains"],
        "objective": best["value"],
        "paper_objective": paper_value,
        "card": f"{cfg.policy}.card.json",
    }
    os.makedirs(out, exist_ok=True)
    _write_json(os.path.join(out, files[0]), gains_doc)
    _write_json(os.path.join(out, files[1]), card)
    progress(
        f"tune {cfg.policy}: {len(history)} trials in {cpu_s:.0f} CPU-s; objective paper "
        f"{paper_value:.4f} -> tuned {best['value']:.4f}; wrote {os.path.join(out, files[0])}"
    )
    return card


def _write_json(path: str, doc: Any) -> None:
    tmp = path + ".tmp"
    with open(tmp, "w", encoding="utf-8") as fh:
        json.dump(doc, fh, indent=2, allow_nan=True, default=float)
        fh.write("\n")
    os.replace(tmp, path)
