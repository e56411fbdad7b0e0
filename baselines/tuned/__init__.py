"""Tuned gains of the tracking laws: search spaces, gains files and the ``<name>_tuned`` policies.

``nh-envs tune`` (:mod:`nh_envs.bench.tune`) searches a law's gains within
:data:`SEARCH_SPACES` and writes a *gains file* (``<name>.json``: the law, its gains, the
objective) and a *card* (``<name>.card.json``: budget, CPU time, seeds, the search history). The
gains files shipped in this directory are registered on import as the baselines
``<name>_tuned``: the law's class with the tuned gains as its defaults (gains given explicitly
still win), so ``make_baseline``, ``nh-envs list``, ``eval`` and ``bench`` know them. A gains
file elsewhere is a policy path (``nh-envs eval --policy DIR/backstepping.json``) through
:func:`load_gains_file`.

Search spaces. The gains dataclasses validate positivity only (``k > 0``), which is not a range
one can search, so each tunable gain gets an explicit log-uniform range here, about
``[paper / 5, paper × 5]`` around the law's paper value (narrower where the law has a stated
stability limit: the wheel loop's bandwidth ``λ ≤ 25 rad/s`` keeps ``K_p dt / J`` ≤ 1 at
dt = 0.02, half the explicit-Euler limit, ``baselines/wheel_pi.py``). Every range is checked
against the dataclass when used: both ends must build a valid gains object.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from ..base import BASELINES, Baseline, make_baseline, register_baseline

__all__ = [
    "GAINS_FILE_KIND",
    "SEARCH_SPACES",
    "SHIPPED_DIR",
    "TunedFactory",
    "check_space",
    "gains_defaults",
    "load_gains_file",
    "read_gains_file",
    "register_tuned",
    "search_space",
    "shipped_tuned",
]

GAINS_FILE_KIND = "nh_envs.tuned_gains"
SHIPPED_DIR = os.path.dirname(os.path.abspath(__file__))

_K = {"k1": (2.0, 50.0), "k2": (1.0, 25.0), "k3": (0.8, 20.0)}  # Kanayama, paper (10, 5, 4)
_PI = {"bandwidth": (2.0, 25.0), "damping": (0.5, 2.0)}  # wheel loop, chosen (10, 1)

#: law -> gain -> (low, high): log-uniform search ranges (module docstring)
SEARCH_SPACES: dict[str, dict[str, tuple[float, float]]] = {
    "kinematic_pvt": dict(_K),
    "kinematic_pi": {**_K, **_PI},
    "ekf_kanayama": {**_K, **_PI},
    "backstepping": {**_K, "k4": (5.0, 125.0)},
    "nn_backstepping": {**_K, "k4": (5.0, 125.0), "kz": (0.25, 6.0)},
    # Dong & Xu (2001), §IV: all 5; Γ: the discrete-time-safe 100 (docs/controllers.md §4)
    "dong_xu_adaptive": {
        "k0": (1.0, 25.0),
        "k1": (1.0, 25.0),
        "k2": (1.0, 25.0),
        "k3": (1.0, 25.0),
        "kp": (1.0, 25.0),
        "gamma": (20.0, 500.0),
    },
}


def search_space(name: str) -> dict[str, tuple[float, float]]:
    """The search ranges of the law ``name`` (a ``ValueError`` naming the tunable laws)."""
    if name not in BASELINES:
        raise ValueError(f"unknown policy {name!r}; tunable: {sorted(SEARCH_SPACES)}")
    if name not in SEARCH_SPACES:
        raise ValueError(f"policy {name!r} has no search space; tunable: {sorted(SEARCH_SPACES)}")
    return dict(SEARCH_SPACES[name])


def gains_defaults(name: str) -> dict[str, Any]:
    """The paper (default) values of the tunable gains of ``name`` (a pair gain: its first
    entry; the search sets both entries to one value)."""
    cls = BASELINES[name]
    g = cls.Gains()
    out = {}
    for k in search_space(name):
        v = getattr(g, k)
        out[k] = float(v[0] if isinstance(v, tuple) else v)
    return out


def _gains_object(name: str, gains: Mapping[str, Any]) -> Any:
    cls = BASELINES[name]
    return cls.Gains(**dict(gains))


def check_space(name: str, space: Mapping[str, tuple[float, float]]) -> None:
    """Every range ``(lo, hi)`` of ``space`` names a tunable gain of ``name``, has
    ``0 < lo < hi`` and both ends build a valid gains object (``ValueError`` naming it)."""
    tunable = search_space(name)
    for k, (lo, hi) in space.items():
        if k not in tunable:
            raise ValueError(
                f"--range {k}: {name!r} has no tunable gain {k!r}; tunable: {sorted(tunable)}"
            )
        if not (lo < hi):
            raise ValueError(f"--range {k}={lo:g}:{hi:g}: the low end must be below the high end")
        for end in (lo, hi):
            try:
                _gains_object(name, {k: end})
            except (TypeError, ValueError) as exc:
                raise ValueError(
                    f"--range {k}={lo:g}:{hi:g} is outside the validated range of "
                    f"{BASELINES[name].Gains.__name__}.{k}: {exc}"
                ) from None
            if end <= 0.0:  # log-uniform search
                raise ValueError(f"--range {k}={lo:g}:{hi:g}: the ends must be > 0")


def read_gains_file(path: str) -> dict[str, Any]:
    """A gains file written by ``nh-envs tune``: ``{"kind", "policy", "name", "gains", ...}``,
    checked (the law exists, its gains build)."""
    with open(path, encoding="utf-8") as fh:
        doc = json.load(fh)
    if not isinstance(doc, dict) or doc.get("kind") != GAINS_FILE_KIND:
        raise ValueError(f'{path}: not a tuned gains file (no "kind": {GAINS_FILE_KIND!r})')
    law = doc.get("policy")
    if law not in BASELINES:
        raise ValueError(f"{path}: unknown baseline {law!r}; choose one of {sorted(BASELINES)}")
    gains = doc.get("gains")
    if not isinstance(gains, dict):
        raise ValueError(f"{path}: 'gains' must be a mapping, got {gains!r}")
    _gains_object(law, gains)  # a clear error naming the gain
    return doc


def register_tuned(
    law: str, gains: Mapping[str, Any], name: str | None = None, card: str | None = None
) -> type[Baseline]:
    """Register ``<law>_tuned`` (or ``name``): the class of ``law`` with ``gains`` as its
    default gains (explicit gains still override them). ``card``: the tuning card, read when
    the fairness table asks what the tuning cost (:func:`tuning_fairness`)."""
    base = BASELINES[law]
    tuned = dict(gains)

    class Tuned(base):  # type: ignore[valid-type, misc]
        tuned_gains = tuned
        tuned_from = law
        fairness = staticmethod(lambda: tuning_fairness(law, card))

        def _make_gains(self, given: dict[str, Any]) -> Any:
            return super()._make_gains({**tuned, **given})

    Tuned.__name__ = Tuned.__qualname__ = f"{base.__name__}Tuned"
    Tuned.__doc__ = f"{base.__name__} with the tuned gains {tuned} (baselines/tuned/)."
    return register_baseline(name or f"{law}_tuned")(Tuned)


def tuning_fairness(law: str, card: str | None) -> dict[str, str]:
    """The fairness row of ``<law>_tuned``: the law's own (``like``) with the tuning budget
    spent and the split, from its card (``nh-envs tune``'s record)."""
    row = {"like": law}
    if card is None or not os.path.isfile(card):
        return {**row, "tuning": "tuned; no card", "tuned_on": "not stated"}
    with open(card, encoding="utf-8") as fh:
        c = json.load(fh)
    seeds = ", ".join(str(k) for k in c.get("tuning_seeds", []))
    return {
        **row,
        "tuning": (
            f"{c['cpu_time_s'] / 60:.1f} CPU-min tuning (Optuna TPE, {c['n_trials']} trials, "
            f"budget {c['budget_cpu_min']:g}; tuning seeds {seeds})"
        ),
        "tuned_on": f"{c.get('suite', 'dev')} (tuning seeds, below the evaluation seeds)",
    }


def shipped_tuned() -> list[str]:
    """The gains files shipped in :data:`SHIPPED_DIR`, sorted."""
    return sorted(
        os.path.join(SHIPPED_DIR, f)
        for f in os.listdir(SHIPPED_DIR)
        if f.endswith(".json") and not f.endswith(".card.json")
    )


@dataclass(frozen=True)
class TunedFactory:
    """A policy factory (``nh_envs.evaluation.policy``) of a gains file outside the shipped
    directory: ``name`` is ``<law>_tuned``."""

    name: str
    law: str
    gains: tuple[tuple[str, Any], ...]
    source: str
    kind = "baseline"

    @property
    def observation_mode(self) -> str:
        return str(BASELINES[self.law].observation_mode)

    @property
    def tasks(self) -> tuple[str, ...]:
        return tuple(BASELINES[self.law].tasks)

    def build(self, env: Any) -> Any:
        return make_baseline(self.law, env, **dict(self.gains))


def load_gains_file(path: str) -> TunedFactory | None:
    """The :class:`TunedFactory` of a gains file, or ``None`` if ``path`` is not one."""
    if not (os.path.isfile(path) and path.endswith(".json")):
        return None
    try:
        with open(path, encoding="utf-8") as fh:
            kind = json.load(fh).get("kind")
    except (OSError, ValueError, AttributeError):
        return None
    if kind != GAINS_FILE_KIND:
        return None
    doc = read_gains_file(path)
    gains = tuple(sorted((k, _jsonable(v)) for k, v in doc["gains"].items()))
    return TunedFactory(f"{doc['policy']}_tuned", doc["policy"], gains, os.path.abspath(path))


def _jsonable(v: Any) -> Any:
    return tuple(v) if isinstance(v, list) else v


for _path in shipped_tuned():
    _doc = read_gains_file(_path)
    register_tuned(
        _doc["policy"],
        {k: _jsonable(v) for k, v in _doc["gains"].items()},
        card=os.path.join(SHIPPED_DIR, str(_doc.get("card", ""))) if _doc.get("card") else None,
    )
