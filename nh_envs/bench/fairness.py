"""What each policy knows and what choosing it cost: the fairness table of docs/benchmarks.md
(Kunapuli et al. 2025, "Leveling the playing field": compare controllers only with their
information and tuning budgets stated).

A policy factory may declare ``fairness``: a mapping with the fields of :class:`Fairness` (an
agent's factory derives it from its card; a new policy, the MPC or tuned laws, declares its own
and joins the table); a ``like`` key names a law of :data:`CLASSICAL` whose row fills the fields
the mapping leaves out (a tuned law: the law's knowledge, its own tuning budget). The classical
laws of the four papers, which declare nothing, have their rows in :data:`CLASSICAL` (from their
modules' docstrings and docs/controllers.md).

    python -m nh_envs.bench.fairness [--policies all]     # prints the Markdown table
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields
from typing import Any

__all__ = ["Fairness", "CLASSICAL", "fairness_of", "markdown_table"]


@dataclass(frozen=True, slots=True)
class Fairness:
    """One row of the table (every field a short phrase)."""

    nominal_model: str  # which model of the robot the policy uses
    measurement: str  # what it observes
    feedforward: str  # which reference derivatives it feeds forward
    history: str  # what it remembers across steps
    tuning: str  # what choosing it cost: CPU-minutes, or the paper's gains
    tuned_on: str  # the split (or source) its gains / config were chosen on

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if not isinstance(v, str) or not v:
                raise ValueError(f"Fairness.{f.name} must be a non-empty string, got {v!r}")


_MEAS = "measurement (pose, ν, wheel speeds, reference)"
_PAPER = "gains from the paper or chosen once (docs/controllers.md); no search"
_CHOSEN = "the papers / chosen once"
#: the classical laws of the four papers
CLASSICAL: dict[str, Fairness] = {
    "kinematic_pvt": Fairness(
        "kinematics only (perfect velocity tracking)", _MEAS, "v_r, ω_r", "none", _PAPER, _CHOSEN
    ),
    "backstepping": Fairness(
        "full nominal dynamics (M̄, C, F, B̄)", _MEAS, "v_r, ω_r, v̇_r, ω̇_r", "none", _PAPER, _CHOSEN
    ),
    "nn_backstepping": Fairness(
        "none (a network learns f online)",
        _MEAS,
        "v_r, ω_r, v̇_r, ω̇_r",
        "online NN weights",
        _PAPER,
        _CHOSEN,
    ),
    "fierro_stabilization": Fairness(
        "kinematics + nominal dynamics",
        _MEAS,
        "none (a fixed target)",
        "online NN weights",
        _PAPER,
        _CHOSEN,
    ),
    "kinematic_pi": Fairness(
        "kinematics (nominal r, b) + wheel PI",
        _MEAS,
        "v_r, ω_r",
        "wheel-speed error integral",
        _PAPER,
        _CHOSEN,
    ),
    "ekf_kanayama": Fairness(
        "kinematics, r and b estimated",
        _MEAS,
        "v_r, ω_r",
        "EKF state and wheel PI integral",
        _PAPER,
        _CHOSEN,
    ),
    "dong_xu_adaptive": Fairness(
        "dynamics with m, I estimated",
        _MEAS,
        "v_r, ω_r, v̇_r, ω̇_r",
        "adaptive estimates (m, I)",
        _PAPER,
        _CHOSEN,
    ),
    "slip_frenet": Fairness(
        "slip-aware kinematics (ε-slip model)",
        _MEAS,
        "path speed, curvature",
        "none",
        _PAPER,
        _CHOSEN,
    ),
}


def fairness_of(spec: Any) -> Fairness | None:
    """The row of a policy factory: its own ``fairness``, else :data:`CLASSICAL`'s, else None."""
    own = getattr(spec, "fairness", None)
    if callable(own):
        own = own()
    if isinstance(own, Fairness):
        return own
    if isinstance(own, Mapping):
        like = CLASSICAL.get(str(own.get("like", "")))  # a variant of a law: its row by default
        return Fairness(
            **{
                f.name: str(own.get(f.name, getattr(like, f.name) if like else "not stated"))
                for f in fields(Fairness)
            }
        )
    return CLASSICAL.get(str(getattr(spec, "name", "")))


def markdown_table(specs: Sequence[Any]) -> str:
    """The Markdown table of ``specs`` (a row "not stated" for a policy that declares nothing)."""
    head = [
        "policy",
        "nominal model",
        "observes",
        "feedforward",
        "history",
        "tuning budget",
        "tuned on",
    ]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for s in specs:
        row = fairness_of(s)
        vals = (
            [
                row.nominal_model,
                row.measurement,
                row.feedforward,
                row.history,
                row.tuning,
                row.tuned_on,
            ]
            if row is not None
            else ["not stated"] * 6
        )
        lines.append(f"| {s.name} | " + " | ".join(v.replace("|", "\\|") for v in vals) + " |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="print the fairness table of docs/benchmarks.md")
    ap.add_argument("--policies", default="all")
    a = ap.parse_args(argv)
    from .cli.cmd_bench import select_policies

    specs, notes = select_policies(a.policies)
    for n in notes:
        print(f"note: {n}", file=sys.stderr)
    sys.stdout.write(markdown_table(specs))
    return 0


if __name__ == "__main__":
    sys.exit(main())
