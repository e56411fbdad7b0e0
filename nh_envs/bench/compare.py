"""Two bench output directories, cell by cell: what reproduces and what does not.

``nh-envs compare RUN SNAPSHOT`` (:mod:`nh_envs.bench.cli.cmd_compare`) reads the
``leaderboard.csv`` of both directories, matches their rows by ``(scenario, policy)`` and
compares every cell but ``step_cost_us_*`` (wall time, never reproducible) and ``reason`` (text
that quotes the numbers compared here). A cell is within tolerance when::

    |run - snapshot| <= atol + rtol * |snapshot|        (numpy.isclose, snapshot as reference)

with the per-column tolerances of :func:`tolerance` (or ``--rtol`` / ``--atol`` for every
continuous metric). Equal non-finite values (``nan`` and ``nan``, ``inf`` and ``inf``) and two
empty cells (a metric a row does not have) match. It also lists the episodes whose status
differs (``ok`` against ``failed`` ...) when both directories hold ``episodes.jsonl``.

Why the cells differ at all: numpy, MKL and torch pick their SIMD code by CPU, so the last bits
of float arithmetic differ between machines (docs/reproducibility.md). The float64 baselines
are bit-identical across the machines and dispatch settings measured but where numpy's SIMD
loops enter (nn_backstepping); the float32 agents' actions differ by a few ulps, which a
contracting closed loop keeps near 1e-4 relative at most and a chaotic or marginal episode grows to
percent. The defaults are tight enough to flag the latter
(that is what the command is for) and loose enough to pass the former.
"""

from __future__ import annotations

import csv
import json
import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from .report import CSV_NAME
from .results_store import FILENAME as EPISODES_NAME
from .results_store import read as read_episodes

__all__ = [
    "KEY",
    "EXACT",
    "IGNORED",
    "Tolerance",
    "tolerance",
    "Cell",
    "EpisodeFlip",
    "Comparison",
    "CompareError",
    "compare_dirs",
]

#: the columns that identify a row
KEY = ("scenario", "policy")
#: columns compared exactly: identity, counts and 0/1 outcomes. ``status`` and ``group`` are
#: labels; ``episodes`` counts the suite's seeds; ``failed`` (a count) and ``success_*`` /
#: ``failed_*`` (means of 0/1 per episode) change only when an episode's outcome flips, which
#: is the difference that changes a claim ("never fails", "succeeds on every seed"); ``rank``
#: changes only when two policies' headline means cross, i.e. a ranking that does not reproduce.
EXACT = frozenset(
    {"group", "status", "episodes", "failed", "rank"}
    | {f"{k}_{s}" for k in ("success", "failed") for s in ("mean", "lo", "hi")}
)
#: columns never compared: the policy's wall time per step, and the text of ``reason``
IGNORED = frozenset({f"step_cost_us_{s}" for s in ("mean", "lo", "hi")} | {"reason"})


@dataclass(frozen=True, slots=True)
class Tolerance:
    """``|a - b| <= atol + rtol |b|``; ``exact``: equal strings (after number parsing)."""

    rtol: float = 0.0  # relative [-]
    atol: float = 0.0  # absolute [the metric's unit]
    exact: bool = False

    def __post_init__(self) -> None:
        for name in ("rtol", "atol"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ValueError(f"Tolerance.{name} must be a finite number >= 0, got {v!r}")

    def describe(self) -> str:
        return "exact" if self.exact else f"rtol {self.rtol:g}, atol {self.atol:g}"


#: relative tolerance of the continuous metrics (errors, efforts, rates, slip). Measured
#: (docs/reproducibility.md) on an AVX2 EPYC, native dispatch against ATEN_CPU_CAPABILITY=default
#: MKL_CBWR=COMPATIBLE NPY_DISABLE_CPU_FEATURES=X86_V3, and against the committed snapshot (an
#: AVX-512 machine): the rows of a contracting episode move by 1.2e-4 relative at most (a few
#: float32 ulps of an agent's actions, or numpy's float64 SIMD loops, damped by the loop);
#: the rows of a chaotic or marginal episode by 2.7e-2 to 4.5 (ppo_tracking on fierro_vertical,
#: sac_tracking on fierro_line, nn_backstepping on flex_eps1e-4_lowgrip). 1e-3 sits in that gap
#: (a margin of 8 over the first, 27 under the second) and is what the leaderboard prints: a
#: cell within 1e-3 shows the same 3 significant digits, or the last one off by one.
DEFAULT_RTOL = 1e-3
#: absolute floors [metric unit], far below anything physical: where a metric is ~0 (a
#: steady-state error of 1e-9 m, a slip of 1e-12 m/s) the relative test alone would flag the
#: rounding of a number that means "zero".
_ATOL = {
    "rmse_pos": 1e-9,  # [m] 1 nm
    "rmse_pos_ss": 1e-9,  # [m]
    "max_pos": 1e-9,  # [m]
    "rmse_heading": 1e-9,  # [rad] 1 nrad
    "rmse_vel": 1e-9,  # [m/s, rad/s]
    "effort": 1e-9,  # [N² m²]
    "torque_rate": 1e-9,  # [N m]
    "peak_slip": 1e-9,  # [m/s]
    "progress": 1e-9,  # [1] a ratio of distances of order 1
    # a fraction of steps: a torque within one ulp of the limit counts or not, one step in the
    # 1,000 of a default row (20 s at dt = 0.02 s)
    "saturation": 1e-3,
}


def tolerance(column: str, rtol: float | None = None, atol: float | None = None) -> Tolerance:
    """The tolerance of a leaderboard column (``rmse_pos_mean`` ...): exact for :data:`EXACT`,
    else :data:`DEFAULT_RTOL` and the metric's absolute floor, replaced by ``rtol`` / ``atol``
    when given. A column this module does not know is compared exactly (a new column must get
    a justified tolerance here before it is compared loosely)."""
    if column in EXACT:
        return Tolerance(exact=True)
    metric = column  # rmse_pos_ss_mean, rmse_pos_ss_iqm_lo ... -> rmse_pos_ss
    for suffix in ("_lo", "_hi", "_mean", "_iqm"):
        metric = metric.removesuffix(suffix)
    if metric not in _ATOL:
        return Tolerance(exact=True)
    return Tolerance(
        rtol=DEFAULT_RTOL if rtol is None else rtol,
        atol=_ATOL[metric] if atol is None else atol,
    )


class CompareError(ValueError):
    """The two directories cannot be compared (missing, unreadable, different rows)."""


@dataclass(frozen=True, slots=True)
class Cell:
    """A cell beyond its tolerance."""

    policy: str
    scenario: str
    column: str
    run: str  # the run's cell, as written
    snapshot: str  # the snapshot's cell
    tol: Tolerance

    @property
    def rel(self) -> float:
        """``|run - snapshot| / |snapshot|`` (nan when not numbers, inf when snapshot is 0)."""
        a, b = _number(self.run), _number(self.snapshot)
        if a is None or b is None or not (math.isfinite(a) and math.isfinite(b)):
            return math.nan
        return abs(a - b) / abs(b) if b else math.inf


@dataclass(frozen=True, slots=True)
class EpisodeFlip:
    """An episode whose status differs between the two runs."""

    policy: str
    scenario: str
    seed: int
    run: str  # its status in the run
    snapshot: str
    reason: str  # the failing side's reason


@dataclass(frozen=True, slots=True)
class Comparison:
    """The outcome of :func:`compare_dirs`."""

    rows: int  # (scenario, policy) rows compared
    cells: int  # cells compared
    identical: int  # cells equal as written (bit for bit)
    beyond: tuple[Cell, ...]
    flips: tuple[EpisodeFlip, ...]
    notes: tuple[str, ...] = field(default=())

    @property
    def ok(self) -> bool:
        return not self.beyond and not self.flips


def _number(text: str) -> float | None:
    try:
        return float(text)
    except ValueError:
        return None


def _within(a: str, b: str, tol: Tolerance) -> bool:
    if a == b:
        return True
    x, y = _number(a), _number(b)
    if x is None or y is None:
        return False  # text against a different text, or against an empty cell
    if tol.exact or not (math.isfinite(x) and math.isfinite(y)):
        return x == y  # "1" and "1.0"; nan never equals (a == b caught "nan" and "nan")
    return abs(x - y) <= tol.atol + tol.rtol * abs(y)


def _read_csv(directory: str, label: str) -> tuple[list[str], dict[tuple[str, str], dict]]:
    if not os.path.isdir(directory):
        what = "is a file, not a directory" if os.path.exists(directory) else "does not exist"
        raise CompareError(f"{label} {directory} {what}; give a bench output directory")
    path = os.path.join(directory, CSV_NAME)
    if not os.path.isfile(path):
        raise CompareError(f"{label} {directory} has no {CSV_NAME} (not an nh-envs bench output)")
    try:
        with open(path, newline="", encoding="utf-8") as fh:
            reader = csv.DictReader(fh)
            cols = list(reader.fieldnames or [])
            body = list(reader)
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise CompareError(f"{label} {path}: cannot read it ({exc})") from None
    missing = [k for k in KEY if k not in cols]
    if missing:
        raise CompareError(f"{label} {path}: no column(s) {missing} (not a leaderboard.csv)")
    rows: dict[tuple[str, str], dict] = {}
    for i, row in enumerate(body, start=2):
        if None in row or any(v is None for v in row.values()):
            raise CompareError(f"{label} {path}: line {i} has not {len(cols)} cells")
        key = (row["scenario"], row["policy"])
        if key in rows:
            raise CompareError(f"{label} {path}: the row {key[0]} / {key[1]} repeats (line {i})")
        rows[key] = row
    return cols, rows


def _listing(keys: Sequence[tuple[str, str]], most: int = 4) -> str:
    shown = ", ".join(f"{s} / {p}" for s, p in keys[:most])
    return shown + (f" and {len(keys) - most} more" if len(keys) > most else "")


def _episodes(directory: str) -> dict[tuple[str, str, int], Mapping[str, Any]] | None:
    path = os.path.join(directory, EPISODES_NAME)
    if not os.path.isfile(path):
        return None
    try:
        return {(r["scenario"], r["policy"], int(r["seed"])): r for r in read_episodes(path)}
    except (OSError, ValueError, KeyError, TypeError, json.JSONDecodeError) as exc:
        raise CompareError(f"{path}: cannot read it ({exc})") from None


def compare_dirs(
    run: str, snapshot: str, *, rtol: float | None = None, atol: float | None = None
) -> Comparison:
    """Compare the bench outputs ``run`` and ``snapshot`` (module docstring); a
    :class:`CompareError` when they cannot be compared."""
    for name, v in (("--rtol", rtol), ("--atol", atol)):
        if v is not None and not (math.isfinite(v) and v >= 0):
            raise CompareError(f"{name} must be a finite number >= 0, got {v!r}")
    cols_a, rows_a = _read_csv(run, "RUN")
    cols_b, rows_b = _read_csv(snapshot, "SNAPSHOT")
    if cols_a != cols_b:
        only_a = [c for c in cols_a if c not in cols_b]
        only_b = [c for c in cols_b if c not in cols_a]
        raise CompareError(
            f"the leaderboards have different columns (only in RUN: {only_a}, only in "
            f"SNAPSHOT: {only_b}); they come from different nh-envs versions"
        )
    if set(rows_a) != set(rows_b):
        rows_only_a = sorted(set(rows_a) - set(rows_b))
        rows_only_b = sorted(set(rows_b) - set(rows_a))
        raise CompareError(
            "the leaderboards have different (scenario, policy) rows (only in RUN: "
            f"{_listing(rows_only_a) or 'none'}; only in SNAPSHOT: "
            f"{_listing(rows_only_b) or 'none'}); "
            "run the same suite and policies"
        )
    tols = {c: tolerance(c, rtol, atol) for c in cols_a if c not in IGNORED and c not in KEY}
    beyond: list[Cell] = []
    identical = 0
    for key in sorted(rows_a, key=lambda k: (k[1], k[0])):  # grouped by policy, then scenario
        a, b = rows_a[key], rows_b[key]
        for col, tol in tols.items():
            identical += a[col] == b[col]
            if not _within(a[col], b[col], tol):
                beyond.append(Cell(key[1], key[0], col, a[col], b[col], tol))
    flips, notes = _flips(run, snapshot)
    cells = len(rows_a) * len(tols)
    return Comparison(len(rows_a), cells, identical, tuple(beyond), flips, notes)


def _flips(run: str, snapshot: str) -> tuple[tuple[EpisodeFlip, ...], tuple[str, ...]]:
    """The episodes whose status differs, from both ``episodes.jsonl`` (a note if one is not
    there: the leaderboard's ``failed`` counts are then the only check of the outcomes)."""
    ea, eb = _episodes(run), _episodes(snapshot)
    missing = [d for d, e in ((run, ea), (snapshot, eb)) if e is None]
    if ea is None or eb is None:
        return (), (
            f"no {EPISODES_NAME} in {' and '.join(missing)}: episode statuses not compared "
            "(the leaderboard's failed counts are)",
        )
    flips = []
    for key in sorted(set(ea) & set(eb), key=lambda k: (k[1], k[0], k[2])):
        sa, sb = str(ea[key].get("status")), str(eb[key].get("status"))
        if sa != sb:
            why = ea[key] if sa != "ok" else eb[key]
            flips.append(EpisodeFlip(key[1], key[0], key[2], sa, sb, str(why.get("reason", ""))))
    notes = []
    unmatched = len(set(ea) ^ set(eb))
    if unmatched:
        notes.append(f"{unmatched} episode(s) are in only one {EPISODES_NAME} (not compared)")
    return tuple(flips), tuple(notes)
