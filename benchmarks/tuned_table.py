"""Paper gains against tuned gains, from the shipped cards (``baselines/tuned/*.card.json``).

Prints two Markdown tables (docs/controllers.md, "Tuned gains"):

* per law: the budget actually spent, trials, the objective of the paper gains and of the tuned
  ones, and the gains;
* per law: where the tuned gains gain and lose on the tuning seeds: the mean
  ``log10(rmse_pos_ss)`` over the nominal rows (group ``reference``) and over the perturbed rows
  (every other group), the rows whose error went down / up by more than 10 %, and the nominal
  rows where the tuned gains lose to the paper gains at all (the tune objective's nominal
  guard; a card written before the guard may have some).

Run: ``python benchmarks/tuned_table.py [DIR]`` (default: the shipped ``baselines/tuned``).
"""

from __future__ import annotations

import glob
import json
import math
import os
import sys
from typing import Any

_HERE = os.path.dirname(os.path.abspath(__file__))
SHIPPED = os.path.join(_HERE, "..", "baselines", "tuned")


def _mean_log(per: dict[str, Any], rows: list[str]) -> float:
    vals = [
        math.log10(max(per[r]["rmse_pos_ss"], 1e-6))
        for r in rows
        if r in per and math.isfinite(per[r]["rmse_pos_ss"])
    ]
    return sum(vals) / len(vals) if vals else math.nan


def _gains(g: dict[str, float]) -> str:
    return ", ".join(f"{k} {v:.3g}" for k, v in g.items())


def main(folder: str = SHIPPED) -> None:
    cards = [json.load(open(p)) for p in sorted(glob.glob(os.path.join(folder, "*.card.json")))]
    if not cards:
        print(f"no cards in {folder}")
        return
    print(
        "| law | CPU-min spent (budget) | trials | objective paper | objective tuned | paper gains | tuned gains |"
    )
    print("|---|---|---|---|---|---|---|")
    for c in cards:
        print(
            f"| `{c['policy']}` | {c['cpu_time_s'] / 60:.1f} ({c['budget_cpu_min']:g}) | "
            f"{c['n_trials']} | {c['paper']['value']:.3f} | {c['best']['value']:.3f} | "
            f"{_gains(c['paper']['gains'])} | {_gains(c['best']['gains'])} |"
        )
    print()
    print(
        "| law | nominal rows: paper → tuned | perturbed rows: paper → tuned | rows better / worse (> 10 %) | nominal rows lost | episode cap [s] |"
    )
    print("|---|---|---|---|---|---|")
    for c in cards:
        groups = {sc["name"]: sc["group"] for sc in c["scenarios"]}
        nominal = [n for n, g in groups.items() if g == "reference"]
        perturbed = [n for n, g in groups.items() if g != "reference"]
        pp, tp = c["paper"]["per_scenario"], c["best"]["per_scenario"]
        better = worse = 0
        lost = [
            n
            for n in nominal
            if tp.get(n, {}).get("rmse_pos_ss", math.nan)
            > pp.get(n, {}).get("rmse_pos_ss", math.inf)
        ]
        for n in groups:
            a, b = (
                pp.get(n, {}).get("rmse_pos_ss", math.nan),
                tp.get(n, {}).get("rmse_pos_ss", math.nan),
            )
            if math.isfinite(a) and math.isfinite(b):
                better += b < 0.9 * a
                worse += b > 1.1 * a
        print(
            f"| `{c['policy']}` | {_mean_log(pp, nominal):.2f} → {_mean_log(tp, nominal):.2f} | "
            f"{_mean_log(pp, perturbed):.2f} → {_mean_log(tp, perturbed):.2f} | "
            f"{better} / {worse} of {len(groups)} | {len(lost)} of {len(nominal)} | "
            f"{c['max_duration_s']} |"
        )


if __name__ == "__main__":
    main(*sys.argv[1:])
