"""The learned agents against the targets of docs/benchmarks.md, from a bench's output folder.

Run: ``python benchmarks/agent_targets.py results/`` (what ``make bench`` writes: the test
split; a path to its ``leaderboard.csv`` works too). It reads ``run.json`` (which policies are
learned), ``episodes.jsonl`` (every run: training seed × evaluation episode), ``leaderboard.csv``
and ``aggregate.csv``, and prints, on ``rmse_pos_ss`` (the headline) under the protocol's rules
(:mod:`nh_envs.bench.protocol`: nothing is decided below the tracking resolution or inside
overlapping intervals):

* each residual agent against the baseline it corrects: the scenarios where its IQM is within
  1.05 × the baseline's + 0.1 mm ("never worse") and, over the perturbed groups, where it is
  *clearly* better (the IQM gap exceeds the resolution and the 95 % interval of the difference
  excludes zero);
* for each agent, the perturbed scenarios where it is clearly better than every classical
  policy;
* the moonshot: the best learned and the best classical IQM score on the perturbed groups, and
  the best learned agent's probability of improvement over the best classical policy, with the
  perturbed groups where its interval's lower bound is above 0.5;
* the best pure agent on the nominal references (group ``reference``);
* the agents' ``torque_rate`` against backstepping's on the same scenario.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
from collections import defaultdict
from pathlib import Path

import numpy as np

from nh_envs.bench.aggregates import BEST_CLASSICAL
from nh_envs.bench.aggregates import CSV_NAME as AGG_CSV
from nh_envs.bench.protocol import PERTURBED_GROUPS, RESOLUTION, Cell, clearly_better, failed_run
from nh_envs.bench.results_store import FILENAME, read
from nh_envs.bench.stats import iqm

#: "never worse": within this factor of the baseline's IQM ...
NEVER_WORSE_REL = 1.05
#: ... plus this [m] (docs/benchmarks.md, Targets)
NEVER_WORSE_ABS = 1e-4


def _residual_of(card_dir: Path) -> dict[str, str]:
    out = {}
    for card in sorted(card_dir.glob("*/card.json")):
        c = json.loads(card.read_text())
        if c.get("residual"):
            out[card.parent.name] = c["residual"]["baseline"]
    return out


def _cells(folder: Path) -> dict[tuple[str, str], Cell]:
    runs: dict[tuple[str, str], list[dict]] = defaultdict(list)
    for rec in read(folder / FILENAME):
        if rec["status"] in ("ok", "failed"):
            runs[(rec["scenario"], rec["policy"])].append(rec)
    out = {}
    for key, recs in runs.items():
        vals = tuple(float(r["metrics"]["rmse_pos_ss"]) for r in recs)
        out[key] = Cell(key[1], vals, sum(failed_run(r["status"], r["metrics"]) for r in recs))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("results", help="the output folder of nh-envs bench (or its leaderboard.csv)")
    ap.add_argument(
        "--agents", default=str(Path(__file__).resolve().parents[1] / "agents/pretrained")
    )
    args = ap.parse_args()
    folder = Path(args.results)
    if folder.is_file():
        folder = folder.parent
    run = json.loads((folder / "run.json").read_text())
    kinds = {p["name"]: p.get("kind", "") for p in run["policies"]}
    learned = [p for p, k in kinds.items() if k == "agent"]
    classical = [p for p in kinds if p not in learned]
    rows = list(csv.DictReader(open(folder / "leaderboard.csv")))
    group = {r["scenario"]: r["group"] for r in rows}
    rate = {
        (r["scenario"], r["policy"]): float(r["torque_rate_mean"])
        for r in rows
        if r["status"] == "ok" and r["torque_rate_mean"] not in ("", "nan")
    }
    cells: dict[tuple[str, str], object]
    if (folder / FILENAME).is_file():
        runs = _cells(folder)
        cells = dict(runs)
        val = {
            k: float(iqm(np.where(np.isfinite(c.errors), c.errors, np.inf)))
            for k, c in runs.items()
        }

        def better(a: tuple[str, str], b: tuple[str, str]) -> bool:
            return clearly_better(runs[a], runs[b])

    else:  # a snapshot without its episodes: the CSV's IQM intervals, apart (stricter)
        print(f"note: no {FILENAME} in {folder}: clear = IQM intervals apart, gap > resolution")
        iv = {
            (r["scenario"], r["policy"]): (
                float(r["rmse_pos_ss_iqm"]),
                float(r["rmse_pos_ss_iqm_lo"]),
                float(r["rmse_pos_ss_iqm_hi"]),
                float(r["failed"]) / max(int(r["episodes"]), 1),
            )
            for r in rows
            if r["status"] == "ok" and r.get("rmse_pos_ss_iqm") not in (None, "")
        }
        cells = dict(iv)
        val = {k: v[0] for k, v in iv.items()}

        def better(a: tuple[str, str], b: tuple[str, str]) -> bool:
            x, y = iv[a], iv[b]
            if x[3] != y[3]:
                return x[3] < y[3]
            return y[0] - x[0] > RESOLUTION and x[2] < y[1]

    scen = list(dict.fromkeys(r["scenario"] for r in rows))
    pert = [s for s in scen if group[s] in PERTURBED_GROUPS]
    print(
        f"split {run.get('split')!r}: {len(scen)} scenarios, {len(pert)} perturbed "
        f"({', '.join(PERTURBED_GROUPS)}); training seeds: "
        + ", ".join(f"{p} {len(run.get('training_seeds', {}).get(p, []))}" for p in learned)
        + f"; resolution {RESOLUTION * 1e3:g} mm\n"
    )
    residual = {a: b for a, b in _residual_of(Path(args.agents)).items() if a in learned}
    for a, b in residual.items():
        both = [s for s in scen if (s, a) in cells and (s, b) in cells]
        worse = [s for s in both if val[(s, a)] > NEVER_WORSE_REL * val[(s, b)] + NEVER_WORSE_ABS]
        pb = [s for s in pert if s in both]
        clear = [s for s in pb if better((s, a), (s, b))]
        print(
            f"{a} vs {b}: IQM within {NEVER_WORSE_REL}x + {NEVER_WORSE_ABS * 1e3:g} mm on "
            f"{len(both) - len(worse)}/{len(both)}"
        )
        for s in worse:
            print(f"    worse on {s}: {val[(s, a)] * 1e3:.3f} mm vs {val[(s, b)] * 1e3:.3f} mm")
        print(f"    clearly better on {len(clear)}/{len(pb)} perturbed: {', '.join(clear)}")
    print()
    for a in learned:
        mine = [s for s in pert if (s, a) in cells]
        wins = [
            s
            for s in mine
            if all(better((s, a), (s, c)) for c in classical if (s, c) in cells)
            and any((s, c) in cells for c in classical)
        ]
        print(
            f"{a}: clearly better than every classical policy on {len(wins)}/{len(mine)} perturbed: {', '.join(wins)}"
        )
    print()
    agg_path = folder / AGG_CSV
    if agg_path.is_file():
        agg = list(csv.DictReader(open(agg_path)))
        score = {
            (r["group"], r["policy"]): (float(r["value"]), float(r["lo"]), float(r["hi"]))
            for r in agg
            if r["table"] == "iqm_score"
        }
        poi = {
            (r["group"], r["policy"]): (float(r["value"]), float(r["lo"]), float(r["hi"]))
            for r in agg
            if r["table"] == "poi" and r["opponent"] == BEST_CLASSICAL
        }

        def best(pols: list[str]) -> tuple[str, tuple[float, float, float]] | None:
            have = [(p, score[("perturbed", p)]) for p in pols if ("perturbed", p) in score]
            return max(have, key=lambda ps: ps[1][0]) if have else None

        bl, bc = best(learned), best(classical)
        if bl and bc:
            fmt = "{:.3f} [{:.3f}, {:.3f}]".format
            print(f"moonshot: best learned on the perturbed groups {bl[0]} IQM score {fmt(*bl[1])}")
            print(f"          best classical {bc[0]} {fmt(*bc[1])}")
            verdict = (
                "higher (intervals apart)"
                if bl[1][1] > bc[1][2]
                else "lower (intervals apart)"
                if bl[1][2] < bc[1][1]
                else "not separated"
            )
            print(f"          learned vs classical: {verdict}")
            p = poi.get(("perturbed", bl[0]))
            if p:
                print(f"          P({bl[0]} > best classical) on the perturbed groups: {fmt(*p)}")
            groups = [g for g in PERTURBED_GROUPS if (g, bl[0]) in poi]
            above = [g for g in groups if poi[(g, bl[0])][1] > 0.5]
            print(
                f"          lower bound above 0.5 on {len(above)}/{len(groups)} perturbed groups"
                + (f": {', '.join(above)}" if above else "")
            )
        print()
    nominal = [s for s in scen if group[s] == "reference"]
    pure = [a for a in learned if a not in residual and any((s, a) in cells for s in nominal)]
    for a in pure:
        cs = ", ".join(f"{s} {val[(s, a)] * 1e3:.2f} mm" for s in nominal if (s, a) in cells)
        print(f"pure {a} on the nominal references (IQM): {cs}")
    print()
    for a in learned:
        ratios = [
            rate[(s, a)] / rate[(s, "backstepping")]
            for s in scen
            if (s, a) in rate and (s, "backstepping") in rate and rate[(s, "backstepping")] > 0
        ]
        ratios = [r for r in ratios if math.isfinite(r)]
        if ratios:
            over = sum(r > 3.0 for r in ratios)
            print(
                f"{a}: torque_rate / backstepping's: max {max(ratios):.2f}, > 3x on {over}/{len(ratios)}"
            )


if __name__ == "__main__":
    main()
