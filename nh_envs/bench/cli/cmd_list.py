"""``nh-envs list``: env ids, the installed policies (per group) and the suites."""

from __future__ import annotations

import argparse
import json
from collections.abc import Sequence
from typing import Any

from .arguments import add_json

HELP = "env ids, baselines, agents and suites"
DESCRIPTION = "List the env ids, baselines, shipped agents and suites."


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_json(p, help="print JSON")


def _groups() -> list[tuple[str, bool, list[Any], str]]:
    """``(group, details, entries, note)`` per policy group: entries are dicts (name, tasks,
    observation_mode) for a group with details, else names; ``note`` says why it is empty."""
    from ..policies import providers

    out: list[tuple[str, bool, list[Any], str]] = []
    for p in providers():
        ok, note = p.status()
        if not ok:
            out.append((p.group, False, [], note))
            continue
        if p.details:
            entries: list[Any] = []
            for n in p.names():
                f = p.get(n)
                entries.append(
                    {
                        "name": n,
                        "tasks": list(f.tasks or ()),
                        "observation_mode": f.observation_mode,
                        "unavailable": str(getattr(f, "unavailable", "") or ""),
                    }
                )
            out.append((p.group, True, entries, ""))
        else:
            counts = p.hook("training_seeds")  # optional: {name: training seeds shipped}
            if counts is None:
                out.append((p.group, False, p.names(), ""))
            else:
                out.append(
                    (
                        p.group,
                        False,
                        [{"name": n, "training_seeds": len(counts(n))} for n in p.names()],
                        "",
                    )
                )
    return out


def run(args: argparse.Namespace, argv: Sequence[str]) -> int:
    from ...registration import ENV_IDS
    from ..suites import SUITES

    groups = _groups()
    suites: dict[str, Any] = {}
    for name, fn in sorted(SUITES.items()):
        try:
            suites[name] = len(fn())
        except ImportError as exc:  # a data-file suite without PyYAML
            suites[name] = f"unavailable: {exc}"
    if args.json:
        doc: dict[str, Any] = {"env_ids": sorted(ENV_IDS)}
        for group, _, entries, note in groups:
            doc[group] = entries
            doc[f"{group}_note"] = note
        doc["suites"] = suites
        print(json.dumps(doc, indent=2))
        return 0
    print("env ids:")
    for e in sorted(ENV_IDS):
        print(f"  {e}")
    for group, details, entries, note in groups:
        print(f"{group}:")
        if not entries:
            print(f"  (none{': ' + note if note else ''})")
        for b in entries:
            if details:
                hint = f"  (unavailable: {b['unavailable']})" if b["unavailable"] else ""
                print(
                    f"  {b['name']:24s} tasks={','.join(b['tasks'])}  "
                    f"observation={b['observation_mode']}{hint}"
                )
            elif isinstance(b, dict):
                k = b["training_seeds"]
                seeds = f"{k} training seeds" if k else "1 training seed (the median)"
                print(f"  {b['name']:24s} {seeds}")
            else:
                print(f"  {b}")
    print("suites:")
    for suite, count in suites.items():
        print(f"  {suite:24s} {count}{' scenarios' if isinstance(count, int) else ''}")
    return 0
