"""The bench layer: installed policies by name, scenario suites, the leaderboard, the CLI.

It sits on top of everything (``nh_envs`` core <- ``baselines`` <- ``agents`` <- here) and finds
the policies through the entry points of the group ``nh_envs.policies``
(:mod:`nh_envs.bench.policies`), so a third-party package's policies are listed, evaluated and
benchmarked like the baselines and agents.

* :func:`evaluate`: :func:`nh_envs.evaluation.evaluate` that also takes a name or a path;
* :mod:`~nh_envs.bench.suites`: the scenario suites (``default``, ``smoke``, files);
* :mod:`~nh_envs.bench.leaderboard`, :mod:`~nh_envs.bench.plots`: ``nh-envs bench``'s output;
* :mod:`nh_envs.bench.cli`: the ``nh-envs`` command.
"""

from __future__ import annotations

from functools import update_wrapper
from typing import Any

from ..evaluation import EvalResult
from ..evaluation import evaluate as _evaluate
from .policies import ENTRY_POINT_GROUP, all_policies, providers, resolve_policy

__all__ = ["ENTRY_POINT_GROUP", "evaluate", "resolve_policy", "providers", "all_policies"]


def evaluate(policy: Any, *args: Any, **options: Any) -> EvalResult:
    """:func:`nh_envs.evaluation.evaluate` (the same arguments), where ``policy`` may also be the
    name of an installed policy (a baseline, a shipped agent, a third-party one) or a path to a
    saved one."""
    if isinstance(policy, str) or hasattr(policy, "__fspath__"):
        policy = resolve_policy(policy)
    return _evaluate(policy, *args, **options)


# help() and inspect.signature show the core's arguments (through ``__wrapped__``)
update_wrapper(evaluate, _evaluate, assigned=(), updated=())
