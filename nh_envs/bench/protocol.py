"""The benchmark protocol's rules (docs/benchmarks.md, "The protocol"): the tracking resolution,
the normalized score, when one policy is *clearly* better than another, and the ranks.

**Resolution.** :data:`RESOLUTION` = 0.1 mm, one value for every scenario and policy, chosen
once on the dev split and never tuned per policy: the pose sensors of the suite's robots
(wheel odometry, a mocap or laser fix) resolve millimetres at best, so a difference of a tenth
of that between two controllers says nothing about control. Errors below it tie.

**Clearly better** (:func:`clearly_better`): A beats B on a scenario only if A failed a
smaller fraction of its episodes, or, with equal failures, if B's IQM of ``rmse_pos_ss``
exceeds A's by more than the resolution *and* the 95 % bootstrap interval of the difference
excludes zero (A's and B's runs resampled independently: :mod:`nh_envs.bench.stats`).

**Ranks** (:func:`rank_cells`): a policy's rank in a scenario is ``1 + (the number of policies
clearly better than it) + ½ (the number neither better nor worse)``: the average rank of a tie
group, so below the resolution or inside overlapping intervals nothing is ranked. A **win** is
rank 1 exactly: clearly better than every other policy of the scenario.

**Normalized score** (:func:`score`; in the spirit of Atari's human-normalized score, Mnih et
al. 2015): per episode, on a log scale of ``rmse_pos_ss``, 0 at the scenario's weak reference
``e_0`` and 1 at the resolution, clipped to [0, 1]:

    s = clip( log(e_0 / max(e, r)) / log(e_0 / r), 0, 1 )

The weak reference ``e_0`` is the IQM error of :data:`REFERENCE_POLICY` (zero torque: the
robot left alone, which every policy must beat) on the scenario's seeds, run by the bench
beside the policies (:mod:`nh_envs.bench.reference`). On a path-following row the robot left
alone stays at the start, on the path, and its cross-track error (a few centimetres) is no
scale: there ``e_0`` is the row's lost bound, the cross-track error at which the env ends the
episode (``max_error``, 3 m by default; the zero-torque errors of the tracking rows are 0.4 to
2.8 m). A failed episode scores 0.

**Failed** (:func:`failed_run`): an episode the env ended early (lost, numerical failure,
collision), or one that drove less than :data:`MIN_PROGRESS` of the distance its reference
asks for (the ``progress`` metric; a path follower that stays put keeps its cross-track error
small without doing the task). Failures score 0 and order the ranks first.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from . import stats

__all__ = [
    "RESOLUTION",
    "REFERENCE_POLICY",
    "Cell",
    "score",
    "episode_scores",
    "failed_run",
    "MIN_PROGRESS",
    "clearly_better",
    "rank_cells",
    "standing",
    "PERTURBED_GROUPS",
    "is_learned",
]

#: the tracking resolution [m]: errors below it tie (module docstring)
RESOLUTION = 1e-4
#: the weak reference of the normalized score (score 0)
REFERENCE_POLICY = "zero_torque"
#: a run that drives less than this fraction of the distance its reference asks for failed
MIN_PROGRESS = 0.5
#: the suite groups where the plant or the sensors differ from the nominal model
PERTURBED_GROUPS = ("slip", "payload", "geometry", "disturbance", "noise", "actuation")


def is_learned(spec: object) -> bool:
    """Whether a policy factory is a learned agent (``kind == "agent"``, what the agents'
    plugin declares) rather than a classical law."""
    return getattr(spec, "kind", "") == "agent"


def failed_run(status: str, metrics: Mapping[str, float]) -> bool:
    """Whether a run counts as failed in the protocol (module docstring): the env failed it,
    or its ``progress`` is below :data:`MIN_PROGRESS` (or not a number). A result without the
    metric (written before it existed) is judged by its status alone."""
    if status == "failed":
        return True
    p = metrics.get("progress")
    return p is not None and not float(p) >= MIN_PROGRESS


def score(error: float, failed: bool, reference: float, resolution: float = RESOLUTION) -> float:
    """The normalized score of one episode (module docstring); NaN if ``reference`` is unknown
    or not above the resolution (the scenario has no scale)."""
    if failed or not math.isfinite(error):
        return 0.0
    if not math.isfinite(reference) or reference <= resolution:
        return math.nan
    s = math.log(reference / max(error, resolution)) / math.log(reference / resolution)
    return min(1.0, max(0.0, s))


def episode_scores(errors: Sequence[float], failed: Sequence[bool], reference: float) -> np.ndarray:
    """:func:`score` of each episode."""
    return np.array([score(e, f, reference) for e, f in zip(errors, failed)], dtype=np.float64)


@dataclass(frozen=True, slots=True)
class Cell:
    """One (scenario, policy) for ranking: its runs' errors and failures."""

    policy: str
    errors: tuple[float, ...]  # rmse_pos_ss of every run (training seed × episode) [m]
    failed: int  # failed runs

    def __post_init__(self) -> None:
        if not self.errors:
            raise ValueError(f"cell of policy {self.policy!r} has no runs")

    @property
    def fail_fraction(self) -> float:
        return self.failed / len(self.errors)

    def finite(self) -> np.ndarray:
        e = np.asarray(self.errors, dtype=np.float64)
        return np.where(np.isfinite(e), e, np.inf)


def _replicates(cell: Cell, seed: int) -> tuple[float, np.ndarray]:
    e = cell.finite()
    if not np.all(np.isfinite(e)):
        return math.inf, np.full(stats.N_BOOT, math.inf)
    return float(stats.iqm(e)), stats.stratified_bootstrap([e], seed=seed)


def clearly_better(
    a: Cell,
    b: Cell,
    *,
    resolution: float = RESOLUTION,
    seed: int = 0,
    _reps: dict[str, tuple[float, np.ndarray]] | None = None,
) -> bool:
    """Whether ``a`` is clearly better than ``b`` (module docstring)."""
    if a.fail_fraction != b.fail_fraction:
        return a.fail_fraction < b.fail_fraction
    ra = _reps[a.policy] if _reps else _replicates(a, seed)
    rb = _reps[b.policy] if _reps else _replicates(b, seed + 1)
    if not math.isfinite(ra[0]) or not math.isfinite(rb[0]):
        return math.isfinite(ra[0]) and not math.isfinite(rb[0])
    if rb[0] - ra[0] <= resolution:
        return False
    lo = float(np.quantile(rb[1] - ra[1], (1 - stats.CONFIDENCE) / 2))
    return lo > 0.0


def standing(
    cells: Sequence[Cell], *, resolution: float = RESOLUTION, seed: int = 0
) -> dict[str, tuple[int, int]]:
    """``{policy: (clearly better others, tied others)}`` in one scenario."""
    names = [c.policy for c in cells]
    if len(set(names)) != len(names):
        raise ValueError(f"policy names repeat in one scenario: {names}")
    reps = {c.policy: _replicates(c, seed + i) for i, c in enumerate(cells)}
    better = {
        (a.policy, b.policy): clearly_better(a, b, resolution=resolution, _reps=reps)
        for a in cells
        for b in cells
        if a is not b
    }
    out = {}
    for c in cells:
        above = sum(better[(o.policy, c.policy)] for o in cells if o is not c)
        tied = sum(
            not better[(o.policy, c.policy)] and not better[(c.policy, o.policy)]
            for o in cells
            if o is not c
        )
        out[c.policy] = (above, tied)
    return out


def rank_cells(
    cells: Sequence[Cell], *, resolution: float = RESOLUTION, seed: int = 0
) -> dict[str, float]:
    """``{policy: rank}`` of one scenario's cells (module docstring)."""
    st = standing(cells, resolution=resolution, seed=seed)
    return {p: 1.0 + above + 0.5 * tied for p, (above, tied) in st.items()}
