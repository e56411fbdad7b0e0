"""Policy resolution for the evaluator and the CLI: a name, a path or an object -> :class:`PolicySpec`.

A :class:`PolicySpec` is a picklable recipe: ``build(env)`` makes a fresh policy for one
episode (so every episode starts from the same policy, serial or in a worker process). Three
kinds, handled identically by the evaluator:

* ``baseline``: a name of :data:`baselines.BASELINES`, built by
  ``baselines.make_baseline(name, env, **options)`` (it reads the env's nominal robot and dt);
* ``agent``: a shipped agent's name (``agents.shipped()``) or a path, loaded by
  ``agents.load(path)``; the loaded object is cached per process and deep-copied per episode;
* ``object``: any object with SB3's ``predict``, deep-copied per episode.

Every policy declares ``observation_mode`` (``"measurement"`` or ``"task"``; default
``"task"``, SB3's models) and may declare ``tasks`` (the tasks it can run; missing = any) and
``wrap_env(env) -> env`` (applied by the evaluator to every policy that has it). ``torch``,
``stable_baselines3`` and ``agents`` are imported only when an agent is asked for.
"""

from __future__ import annotations

import copy
import importlib
import os
from dataclasses import dataclass, field
from typing import Any

__all__ = [
    "PolicySpec",
    "NotApplicableError",
    "not_applicable_errors",
    "resolve_policy",
    "baseline_names",
    "agent_names",
    "agents_status",
    "all_policies",
    "OBSERVATION_MODES",
]

OBSERVATION_MODES = ("task", "measurement")
_AGENT_HINT = "pip install 'nh-envs[rl]'"


class NotApplicableError(ValueError):
    """The policy cannot run this scenario (its task, plant or observation)."""


def not_applicable_errors() -> tuple[type[BaseException], ...]:
    """The exception types that mean "not applicable" (ours and the baselines' own)."""
    types: list[type[BaseException]] = [NotApplicableError]
    try:
        from baselines.base import NotApplicableError as BaselineNA
    except ImportError:
        pass
    else:
        types.append(BaselineNA)
    return tuple(types)


_AGENT_CACHE: dict[str, Any] = {}


def _agents_module() -> Any:
    """``agents`` with torch and SB3, or an ImportError naming the extra to install."""
    try:
        importlib.import_module("torch")
        importlib.import_module("stable_baselines3")
    except ImportError as exc:
        raise ImportError(
            f"agents need torch and stable-baselines3 ({exc.name} is missing); "
            f"install them with: {_AGENT_HINT}"
        ) from exc
    mod = importlib.import_module("agents")
    for fn in ("shipped", "load"):
        if not callable(getattr(mod, fn, None)):
            raise ImportError(
                f"the agents package has no {fn}() yet (agents.shipped/agents.load are its API)"
            )
    return mod


def _load_agent(source: str) -> Any:
    if source not in _AGENT_CACHE:
        _AGENT_CACHE[source] = _agents_module().load(source)
    return _AGENT_CACHE[source]


@dataclass(frozen=True)
class PolicySpec:
    """A picklable recipe for a policy; :meth:`build` makes a fresh one for an env."""

    name: str
    kind: str  # "baseline" | "agent" | "object"
    observation_mode: str  # the observation the policy reads: "task" | "measurement"
    tasks: tuple[str, ...] | None = None  # tasks it can run (None: any)
    source: Any = None  # baseline name, agent name/path, or the policy object
    options: tuple[tuple[str, Any], ...] = field(default=())  # baseline gains

    def __post_init__(self) -> None:
        if self.kind not in ("baseline", "agent", "object"):
            raise ValueError(
                f"PolicySpec.kind must be baseline, agent or object, got {self.kind!r}"
            )
        if self.observation_mode not in OBSERVATION_MODES:
            raise ValueError(
                f"policy {self.name!r} declares observation_mode={self.observation_mode!r}; "
                f"it must be one of {OBSERVATION_MODES}"
            )

    def applicable(self, task: str) -> bool:
        """Whether the policy declares it can run ``task``."""
        return self.tasks is None or task in self.tasks

    def build(self, env: Any) -> Any:
        """A fresh policy for ``env`` (raises a not-applicable error if it cannot run it)."""
        if self.kind == "baseline":
            from baselines.base import make_baseline

            return make_baseline(str(self.source), env, **dict(self.options))
        if self.kind == "agent":
            cached = _load_agent(str(self.source))
            try:
                return copy.deepcopy(cached)
            except Exception:  # an unpicklable model: load a fresh one
                return _agents_module().load(str(self.source))
        return copy.deepcopy(self.source)


def _declared(obj: Any, name: str) -> tuple[str, tuple[str, ...] | None]:
    if not callable(getattr(obj, "predict", None)):
        raise TypeError(
            f"policy {name!r} ({type(obj).__name__}) has no predict(observation, state, "
            "episode_start, deterministic) method (SB3's predict protocol)"
        )
    mode = getattr(obj, "observation_mode", "task")
    tasks = getattr(obj, "tasks", None)
    return str(mode), (None if tasks is None else tuple(tasks))


def baseline_names() -> list[str]:
    """The registered baselines (imports the ``baselines`` package)."""
    try:
        import baselines
    except ImportError:
        return []
    return sorted(baselines.BASELINES)


def agents_status() -> tuple[bool, str]:
    """``(available, note)``: whether shipped agents can be listed and loaded here."""
    try:
        _agents_module()
    except ImportError as exc:
        return False, str(exc)
    return True, ""


def agent_names() -> list[str]:
    """The shipped agents (empty without torch / SB3 / the agents package)."""
    ok, _ = agents_status()
    if not ok:
        return []
    return sorted(_agents_module().shipped())


def _agent_spec(name: str, source: str) -> PolicySpec:
    obj = _load_agent(source)
    mode, tasks = _declared(obj, name)
    return PolicySpec(name, "agent", mode, tasks, source)


def resolve_policy(policy: Any, **options: Any) -> PolicySpec:
    """A :class:`PolicySpec` from a spec, a baseline or shipped agent name, a path, or an object.

    ``options`` are baseline gains (only for a baseline name).
    """
    if isinstance(policy, PolicySpec):
        if options:
            raise TypeError("resolve_policy got options for an existing PolicySpec")
        return policy
    if isinstance(policy, (str, os.PathLike)):
        name = os.fspath(policy)
        if name in baseline_names():
            import baselines

            cls = baselines.BASELINES[name]
            return PolicySpec(
                name,
                "baseline",
                str(cls.observation_mode),
                tuple(cls.tasks),
                name,
                tuple(sorted(options.items())),
            )
        if options:
            raise TypeError(f"options {sorted(options)} apply to baselines only, not {name!r}")
        ok, note = agents_status()
        if ok and name in agent_names():
            return _agent_spec(name, name)
        if os.path.exists(name):
            if not ok:
                raise ImportError(f"cannot load the agent at {name!r}: {note}")
            return _agent_spec(os.path.basename(os.path.normpath(name)), os.path.abspath(name))
        known = baseline_names() + agent_names()
        hint = "" if ok else f" (agents are not available: {note})"
        raise ValueError(
            f"unknown policy {name!r}: not a baseline, a shipped agent or an existing path; "
            f"choose one of {known}{hint}"
        )
    if options:
        raise TypeError("options apply to baseline names only")
    name = str(getattr(policy, "name", "") or type(policy).__name__)
    mode, tasks = _declared(policy, name)
    return PolicySpec(name, "object", mode, tasks, policy)


def all_policies(include_agents: bool = True) -> tuple[list[PolicySpec], str]:
    """Every registered baseline, then every shipped agent; and a note if agents are skipped."""
    specs = [resolve_policy(n) for n in baseline_names()]
    note = ""
    if include_agents:
        ok, why = agents_status()
        if ok:
            specs += [_agent_spec(n, n) for n in agent_names()]
        else:
            note = f"agents skipped: {why}"
    return specs, note
