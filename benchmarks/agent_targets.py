"""The learned agents against the targets of docs/benchmarks.md, from a leaderboard CSV.

Run: ``python benchmarks/agent_targets.py results/leaderboard.csv`` (what ``make bench``
writes). It prints, on ``rmse_pos_ss`` (the headline):

* each residual agent against the baseline it corrects: the scenarios where it is within
  1.05 × the baseline + 0.1 mm ("never worse") and where it is strictly better, over the
  perturbed groups, and how many of those by a margin that means something (more than
  :data:`CLEAR_ABS` and :data:`CLEAR_REL` of the baseline's value: two errors of a few
  nanometres differ by float noise, not by control);
* for each agent, the perturbed scenarios where it beats every baseline (with the same
  margin count);
* the best pure agent on the nominal references;
* the agents' ``torque_rate`` against backstepping's on the same scenario.
"""

from __future__ import annotations

import argparse
import csv
import json
from collections import defaultdict
from pathlib import Path

PERTURBED = ("slip", "payload", "geometry", "disturbance", "noise", "actuation")
NOMINAL = ("lemniscate", "figure_eight", "spline_9001", "spline_9002")
BASELINES = (
    "backstepping",
    "dong_xu_adaptive",
    "ekf_kanayama",
    "fierro_stabilization",
    "kinematic_pi",
    "kinematic_pvt",
    "nn_backstepping",
    "slip_frenet",
)


#: a "clear" improvement: by more than this [m] ...
CLEAR_ABS = 1e-6
#: ... and by more than this fraction of the value it improves on
CLEAR_REL = 0.01


def _clearly(value: float, than: float) -> bool:
    """``value`` is below ``than`` by more than :data:`CLEAR_ABS` and :data:`CLEAR_REL`."""
    return than - value > max(CLEAR_ABS, CLEAR_REL * than)


def _residual_of(card_dir: Path) -> dict[str, str]:
    out = {}
    for card in sorted(card_dir.glob("*/card.json")):
        c = json.loads(card.read_text())
        if c.get("residual"):
            out[card.parent.name] = c["residual"]["baseline"]
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("csv", help="leaderboard.csv of nh-envs bench")
    ap.add_argument(
        "--agents", default=str(Path(__file__).resolve().parents[1] / "agents/pretrained")
    )
    args = ap.parse_args()
    rows = list(csv.DictReader(open(args.csv)))
    val: dict[tuple[str, str], float] = {}
    rate: dict[tuple[str, str], float] = {}
    group: dict[str, str] = {}
    policies: list[str] = []
    for r in rows:
        if r["status"] not in ("ok", "failed") or r["rmse_pos_ss_mean"] in ("", "nan"):
            continue
        key = (r["scenario"], r["policy"])
        val[key] = float(r["rmse_pos_ss_mean"])
        rate[key] = float(r["torque_rate_mean"])
        group[r["scenario"]] = r["group"]
        if r["policy"] not in policies:
            policies.append(r["policy"])
    agents = [p for p in policies if p not in BASELINES]
    residual = _residual_of(Path(args.agents))
    scen = sorted(group)
    pert = [s for s in scen if group[s] in PERTURBED]
    print(f"{len(scen)} scenarios, {len(pert)} perturbed ({', '.join(PERTURBED)})\n")
    for a, b in residual.items():
        both = [s for s in scen if (s, a) in val and (s, b) in val]
        worse = [s for s in both if val[(s, a)] > 1.05 * val[(s, b)] + 1e-4]
        pb = [s for s in pert if s in both]
        better = [s for s in pb if val[(s, a)] < val[(s, b)]]
        print(f"{a} vs {b}: within 1.05x + 0.1 mm on {len(both) - len(worse)}/{len(both)}")
        for s in worse:
            print(f"    worse on {s}: {val[(s, a)] * 1e3:.3f} mm vs {val[(s, b)] * 1e3:.3f} mm")
        print(f"    strictly better on {len(better)}/{len(pb)} perturbed: {', '.join(better)}")
        clear = [s for s in better if _clearly(val[(s, a)], val[(s, b)])]
        print(
            f"    of which by more than {CLEAR_ABS * 1e6:.0f} µm and {CLEAR_REL:.0%}: {len(clear)}"
        )
    print()
    wins: dict[str, list[str]] = defaultdict(list)
    clear_wins: dict[str, int] = defaultdict(int)
    for s in pert:
        base = [val[(s, b)] for b in BASELINES if (s, b) in val]
        for a in agents:
            if (s, a) in val and base and val[(s, a)] < min(base):
                wins[a].append(s)
                clear_wins[a] += _clearly(val[(s, a)], min(base))
    for a in agents:
        n = len([s for s in pert if (s, a) in val])
        print(f"{a}: beats every baseline on {len(wins[a])}/{n} perturbed: {', '.join(wins[a])}")
        if wins[a]:
            print(
                f"    of which by more than {CLEAR_ABS * 1e6:.0f} µm and {CLEAR_REL:.0%}: {clear_wins[a]}"
            )
    print()
    pure = [a for a in agents if a not in residual and any((s, a) in val for s in NOMINAL)]
    for a in pure:
        cells = ", ".join(f"{s} {val[(s, a)] * 1e3:.2f} mm" for s in NOMINAL if (s, a) in val)
        print(f"pure {a} on the nominal references: {cells}")
    print()
    for a in agents:
        ratios = [
            rate[(s, a)] / rate[(s, "backstepping")]
            for s in scen
            if (s, a) in rate and (s, "backstepping") in rate and rate[(s, "backstepping")] > 0
        ]
        if ratios:
            over = sum(r > 3.0 for r in ratios)
            print(
                f"{a}: torque_rate / backstepping's: max {max(ratios):.2f}, > 3x on {over}/{len(ratios)}"
            )


if __name__ == "__main__":
    main()
