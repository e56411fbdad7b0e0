"""Every training seed of a learned policy in the bench (docs/benchmarks.md, "The protocol").

A policy factory may have ``seed_factories()``: one factory per shipped training seed, each
with ``policy_name`` (the policy's name in the tables), ``training_seed`` (an int) and a
``name`` of its own (``"<policy>@<seed>"``, unique among the jobs), the shipped (median) seed
first. :func:`expand` replaces such a policy by its seeds; :func:`relabel` gives every finished
episode back its policy's name and its training seed, so a leaderboard row is one
(scenario, policy) over training seeds × evaluation episodes. A factory without
``seed_factories`` (every baseline) runs as it is.

Only the first factory of a policy (its shipped seed) keeps the time series the plots draw
(:func:`series_jobs`): one trajectory per (scenario, policy), as before.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import Any

from ..evaluation import EpisodeResult, Job

__all__ = ["expand", "relabel", "series_jobs", "policy_name", "training_seed"]


def policy_name(spec: Any) -> str:
    """The name of ``spec``'s policy in the tables (its own name if it has no seeds)."""
    return str(getattr(spec, "policy_name", None) or spec.name)


def training_seed(spec: Any) -> int | None:
    seed = getattr(spec, "training_seed", None)
    return None if seed is None else int(seed)


def expand(specs: Sequence[Any]) -> list[Any]:
    """Every factory the bench runs: each policy's seed factories, in order (module docstring)."""
    out: list[Any] = []
    for spec in specs:
        fn = getattr(spec, "seed_factories", None)
        subs = list(fn()) if callable(fn) else [spec]
        if not subs:
            raise ValueError(f"policy {spec.name!r}: seed_factories() returned no seed")
        for s in subs:
            if policy_name(s) != spec.name:
                raise ValueError(
                    f"policy {spec.name!r}: its seed factory {s.name!r} names the policy "
                    f"{policy_name(s)!r}"
                )
        out += subs
    names = [s.name for s in out]
    if len(set(names)) != len(names):
        raise ValueError(f"policy names repeat after expanding the training seeds: {names}")
    return out


def series_jobs(jobs: Sequence[Job], specs: Sequence[Any]) -> list[Job]:
    """``jobs`` with the time series kept only for the first factory of each policy."""
    first: dict[str, str] = {}
    for s in specs:
        first.setdefault(policy_name(s), s.name)
    return [
        j
        if not j.keep_series or first[policy_name(j.spec)] == j.spec.name
        else dataclasses.replace(j, keep_series=False)
        for j in jobs
    ]


def relabel(jobs: Sequence[Job], episodes: Sequence[EpisodeResult]) -> list[EpisodeResult]:
    """Each episode (in job order) under its policy's name, with its training seed."""
    if len(jobs) != len(episodes):
        raise ValueError(f"{len(jobs)} jobs but {len(episodes)} episodes")
    return [
        dataclasses.replace(ep, policy=policy_name(job.spec), training_seed=training_seed(job.spec))
        for job, ep in zip(jobs, episodes)
    ]
