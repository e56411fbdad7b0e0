"""The agent card, ``card.json``: its format number, its fields and their types, and reading it.

:func:`read_card` parses an agent directory's card and checks every field nh-envs reads (and
the type of every descriptive field it writes): a wrong type or value raises
:class:`AgentLoadError` naming the file and the field, e.g. ``card.json: versions must be a
dict {package: version string}, got '2.9.2'``. The card of format :data:`CARD_FORMAT` describes
an agent in the safe format (:mod:`agents.files.safe_format`: its ``policy`` and ``files`` entries);
format :data:`LEGACY_CARD_FORMAT` is that of the pickle-based files (:mod:`agents.files.legacy`).
"""

from __future__ import annotations

import json
import re
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import nh_envs
from nh_envs.validation import (
    InvalidTypeError,
    boolean,
    choice,
    integer,
    known_keys,
    nonneg,
    positive,
    real,
)

from ..training.algorithms import check_algo
from ..wrappers.residual import MAX_SCALE, check_envelope
from .policy_schema import check_policy_entry, is_json_value

__all__ = [
    "AgentLoadError",
    "CARD_FORMAT",
    "LEGACY_CARD_FORMAT",
    "CARD_FILE",
    "read_card",
    "check_card",
    "norm_obs",
    "is_json_value",
]

#: the card format this version writes: an agent in the safe format (agents.files.safe_format)
CARD_FORMAT = 2
#: the card format of the pickle-based agents (model.zip, vecnormalize.pkl; agents.files.legacy)
LEGACY_CARD_FORMAT = 1
#: the card's file name in an agent directory
CARD_FILE = "card.json"

_SHA256 = re.compile(r"[0-9a-f]{64}")


class AgentLoadError(ValueError):
    """An agent file is missing, corrupt, unsafe to load or from an incompatible version."""


def _typed(name: str, value: Any, types: tuple[type, ...], what: str) -> Any:
    # bool is an int: a count or a seed given as true is refused
    if not isinstance(value, types) or (isinstance(value, bool) and bool not in types):
        raise InvalidTypeError(f"{name} must be {what}, got {value!r}")
    return value


def _text(name: str, value: Any) -> str:
    out: str = _typed(name, value, (str,), "a string")
    if not out:
        raise ValueError(f"{name} must be a non-empty string, got ''")
    return out


def _strings(name: str, value: Any) -> dict[str, str]:
    _typed(name, value, (dict,), "a dict {package: version string}")
    for k, v in value.items():
        _typed(f"{name}[{k!r}]", v, (str,), "a version string")
    return dict(value)


def _dict(name: str, value: Any) -> dict[str, Any]:
    return dict(_typed(name, value, (dict,), "a JSON object (dict)"))


def _list(name: str, value: Any) -> list[Any]:
    return list(_typed(name, value, (list,), "a JSON array (list)"))


def _reals(name: str, value: Any) -> list[float]:
    return [real(f"{name}[{i}]", x, finite=False) for i, x in enumerate(_list(name, value))]


def _eval_seeds(name: str, value: Any) -> list[int]:
    seeds = _list(name, value)
    if len(seeds) != 2:
        raise ValueError(f"{name} must be [first, last] seed, got {value!r}")
    return [integer(f"{name}[{i}]", s, lo=0) for i, s in enumerate(seeds)]


def _residual(name: str, value: Any) -> dict[str, Any] | None:
    if value is None:
        return None
    res = known_keys(name, value, ("baseline", "scale", "gains", "envelope"))
    if "baseline" not in res:
        raise ValueError(f"{name} needs a 'baseline' (the baseline's name)")
    _text(f"{name}.baseline", res["baseline"])
    real(f"{name}.scale", res.get("scale", 0.3), lo=0.0, hi=MAX_SCALE)
    if res.get("gains") is not None:
        _dict(f"{name}.gains", res["gains"])
    if res.get("envelope") is not None:
        res["envelope"] = check_envelope(f"{name}.envelope", res["envelope"])
    return res


def _normalize(name: str, value: Any) -> bool | dict[str, Any]:
    if isinstance(value, bool):
        return value
    if not isinstance(value, dict):
        raise InvalidTypeError(
            f"{name} must be a bool or a dict such as {{'norm_obs': true, 'clip_obs': 10.0}}, "
            f"got {value!r}"
        )
    keys = ("enabled", "norm_obs", "norm_reward", "clip_obs", "clip_reward")
    nz = known_keys(name, value, keys)
    for key in keys[:3]:
        if key in nz:
            boolean(f"{name}.{key}", nz[key])
    for key in keys[3:]:
        if key in nz:
            positive(f"{name}.{key}", nz[key])
    return nz


def _files(name: str, value: Any) -> dict[str, str]:
    files = _dict(name, value)
    for k, v in files.items():
        _typed(f"{name}[{k!r}]", v, (str,), "a sha256 hex digest")
        if not _SHA256.fullmatch(v):
            raise ValueError(
                f"{name}[{k!r}] must be a sha256 hex digest (64 hex digits), got {v!r}"
            )
    return files


def _task(name: str, value: Any) -> str:
    """One of the tasks of the registered nh-envs envs (an unknown one would load and then be
    "not applicable" everywhere)."""
    return choice(
        name, _text(name, value), sorted({str(e["task"]) for e in nh_envs.ENV_IDS.values()})
    )


def _optional_text(name: str, value: Any) -> str | None:
    return None if value is None else _text(name, value)


def _optional_dict(name: str, value: Any) -> dict[str, Any] | None:
    return None if value is None else _dict(name, value)


def _optional_count(name: str, value: Any) -> int | None:
    return None if value is None else integer(name, value, lo=0)


def _seconds(name: str, value: Any) -> float:
    return nonneg(name, value)


#: field -> its check (the value as nh-envs reads it); the fields every card needs are
#: :data:`_REQUIRED`, those of the safe format :data:`_REQUIRED_SAFE`
_FIELDS: dict[str, Callable[[str, Any], Any]] = {
    "algo": check_algo,
    "env_id": _text,
    "task": _task,
    "name": _text,
    "command": _text,
    "env_kwargs": _dict,
    "randomize": _optional_dict,
    "residual": _residual,
    "seed": lambda n, v: integer(n, v, lo=0),
    "timesteps": lambda n, v: integer(n, v, lo=0),
    "n_envs": lambda n, v: integer(n, v, lo=1),
    "wall_time_s": _seconds,
    "cpu_time_s": _seconds,
    "eval_wall_time_s": _seconds,
    "steps_per_second": _seconds,
    "load_average": _reals,
    "cpu_count": _optional_count,
    "torch_threads": lambda n, v: integer(n, v, lo=1),
    "normalize": _normalize,
    "config": _dict,
    "config_file": _optional_text,
    "versions": _strings,
    "eval_seeds": _eval_seeds,
    "final_eval": _dict,
    "baseline_eval": _dict,
    "eval_history": _list,
    "train_episodes": _list,
    "created": _text,
    "policy": _dict,  # its entries: agents.files.policy_schema.check_policy_entry
    "files": _files,
    "exported": _dict,
}
_REQUIRED = ("algo", "env_id", "task")
_REQUIRED_SAFE = ("policy", "files")


def check_card(card: Any, where: str = CARD_FILE) -> dict[str, Any]:
    """``card`` (a parsed card.json) with every known field checked (module docstring);
    ``where`` prefixes the error message (the card's path)."""
    if not isinstance(card, dict):
        raise AgentLoadError(f"{where}: corrupt (not a JSON object)")
    fmt = card.get("format")
    if fmt not in (CARD_FORMAT, LEGACY_CARD_FORMAT) or isinstance(fmt, bool):
        raise AgentLoadError(
            f"{where}: card format {fmt!r}, this nh-envs reads formats {LEGACY_CARD_FORMAT} "
            f"(pickle-based) and {CARD_FORMAT}; retrain the agent with this version (its card "
            "records the command)"
        )
    required = _REQUIRED + (_REQUIRED_SAFE if fmt == CARD_FORMAT else ())
    for key in required:
        if key not in card:
            raise AgentLoadError(f"{where}: corrupt (no {key!r} field)")
    try:
        for key, check in _FIELDS.items():
            if key in card:
                check(key, card[key])
        if fmt == CARD_FORMAT:
            check_policy_entry("policy", card["policy"], card["algo"])
    except (TypeError, ValueError) as exc:  # known_keys raises a TypeError for unknown keys
        raise AgentLoadError(f"{where}: {exc}") from None
    return card


def norm_obs(card: Mapping[str, Any]) -> bool:
    """Whether the agent's observations are normalised (the card's ``normalize``)."""
    nz = card.get("normalize") or False
    if isinstance(nz, bool):
        return nz
    return bool(nz.get("norm_obs", False)) and bool(nz.get("enabled", True))


def read_card(directory: Path) -> dict[str, Any]:
    """The checked card of an agent directory; the installed stable-baselines3 must have the
    major version the agent was made with."""
    card_path = directory / CARD_FILE
    if not card_path.is_file():
        raise AgentLoadError(f"{card_path}: missing (an agent directory needs {CARD_FILE})")
    try:
        card = json.loads(card_path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise AgentLoadError(f"{card_path}: corrupt ({exc})") from None
    check_card(card, str(card_path))
    sb3_card = card.get("versions", {}).get("stable_baselines3", "")
    import stable_baselines3 as sb3

    if sb3_card and sb3_card.split(".")[0] != sb3.__version__.split(".")[0]:
        raise AgentLoadError(
            f"{card_path}: trained with stable-baselines3 {sb3_card}, installed "
            f"{sb3.__version__} (major versions differ); install stable-baselines3=={sb3_card}"
        )
    return card
