"""Gymnasium's three autoreset modes for the native vector env, and its vector-info layout.

Gymnasium 1.1+ vector envs take ``autoreset_mode`` (:class:`gymnasium.vector.AutoresetMode`,
https://farama.org/Vector-Autoreset-Mode) and expose it as an attribute and in
``metadata["autoreset_mode"]``; ``SyncVectorEnv(env_fns, autoreset_mode=...)`` defines them:

* ``NEXT_STEP`` (the default): the step after a sub-env ends resets it (its action is ignored)
  and returns the next episode's first observation, reward 0, not terminated, not truncated;
* ``SAME_STEP``: the step that ends a sub-env resets it at once; the returned observation and
  info of that row are the next episode's first, and the last ones are in
  ``info["final_obs"]`` (an object array, ``None`` in the other rows) and ``info["final_info"]``
  (the step's infos of the rows that ended), with the masks ``"_final_obs"`` and
  ``"_final_info"``;
* ``DISABLED``: nothing resets by itself; ``reset(options={"reset_mask": mask})`` (a bool array
  of shape ``(num_envs,)`` with a True) resets the masked rows, the others keep their state and
  last observation, and the info holds the masked rows only. Stepping a sub-env that ended and
  was not reset is an error.

``reset(options={"reset_mask": mask})`` works in every mode, as in ``SyncVectorEnv``. Every key
``k`` of a vector info has its mask ``"_k"`` (the rows that have it; nested dicts too), as
``SyncVectorEnv`` assembles the infos of its sub-envs (``VectorEnv._add_info``).

The functions here build those infos from the native env's batched ones (``(N, ...)`` arrays in
nested dicts; keys that begin with ``_`` are masks); :class:`~nh_envs.vector.NonholonomicVectorEnv`
calls them.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode

__all__ = [
    "AUTORESET_MODES",
    "parse_autoreset_mode",
    "final_infos",
    "put_rows",
    "scatter_rows",
    "split_reset_mask",
    "stack_rows",
    "take_rows",
    "unmask",
    "with_masks",
]

#: the names ``autoreset_mode=`` takes (besides the enum and its values "NextStep", ...)
AUTORESET_MODES: dict[str, AutoresetMode] = {
    "next_step": AutoresetMode.NEXT_STEP,
    "same_step": AutoresetMode.SAME_STEP,
    "disabled": AutoresetMode.DISABLED,
}


def parse_autoreset_mode(value: Any) -> AutoresetMode:
    """``autoreset_mode=`` as an :class:`AutoresetMode`: the enum, its value (``"SameStep"``)
    or its name in any case (``"same_step"``, ``"SAME_STEP"``)."""
    if isinstance(value, AutoresetMode):
        return value
    if isinstance(value, str):
        for mode in AutoresetMode:
            if value == mode.value or value.lower() == mode.name.lower():
                return mode
        raise ValueError(
            f"unknown autoreset_mode {value!r}; choose one of {sorted(AUTORESET_MODES)} "
            "or a gymnasium.vector.AutoresetMode"
        )
    raise TypeError(
        "autoreset_mode must be a gymnasium.vector.AutoresetMode or one of "
        f"{sorted(AUTORESET_MODES)}, got {type(value).__name__}"
    )


def split_reset_mask(
    options: Mapping[str, Any] | None, n: int
) -> tuple[np.ndarray | None, dict[str, Any] | None]:
    """``(reset_mask or None, the other options)`` of ``reset(options=...)``, checked as
    ``SyncVectorEnv`` checks it (a ``(n,)`` bool ndarray with at least one True). The caller's
    dict is not changed."""
    if options is None or "reset_mask" not in options:
        return None, None if options is None else dict(options)
    rest = {k: v for k, v in options.items() if k != "reset_mask"}
    mask = options["reset_mask"]
    if not isinstance(mask, np.ndarray):
        raise TypeError(f"options['reset_mask'] must be a numpy array, got {type(mask).__name__}")
    if mask.shape != (n,):
        raise ValueError(f"options['reset_mask'] must have shape ({n},), got {mask.shape}")
    if mask.dtype != np.bool_:
        raise TypeError(f"options['reset_mask'] must have dtype bool, got {mask.dtype}")
    if not mask.any():
        raise ValueError("options['reset_mask'] must have at least one True (the rows to reset)")
    return mask.copy(), rest or None


def with_masks(info: Mapping[str, Any], mask: np.ndarray) -> dict[str, Any]:
    """A batched ``info`` without masks, with Gymnasium's mask ``"_k"`` = ``mask`` next to every
    key ``k`` (recursively; a copy of ``mask`` each)."""
    out: dict[str, Any] = {}
    copy = mask.copy
    for key, value in info.items():  # dict, not the Mapping ABC: a cheap check at every step
        out[key] = with_masks(value, mask) if isinstance(value, dict) else value
        out["_" + key] = copy()
    return out


def unmask(info: dict[str, Any], keys: Any, rows: np.ndarray) -> None:
    """Clear the masks of ``keys`` (and of everything nested under them) at ``rows``, in place:
    those rows do not report them (a sub-env whose step failed reports only its errors)."""
    for key in keys:
        if key not in info:
            continue
        info[f"_{key}"][rows] = False
        if isinstance(info[key], Mapping):
            unmask(info[key], [k for k in info[key] if not k.startswith("_")], rows)


def take_rows(info: Mapping[str, Any], idx: np.ndarray) -> dict[str, Any]:
    """The rows ``idx`` of every array of a batched info, masks included (recursively, copies)."""
    return {
        k: take_rows(v, idx) if isinstance(v, Mapping) else np.asarray(v)[idx]
        for k, v in info.items()
    }


def put_rows(info: dict[str, Any], rows: Mapping[str, Any], idx: np.ndarray) -> None:
    """Write the rows' infos ``rows`` (arrays of ``len(idx)`` rows, masks included) into the
    batched ``info`` at ``idx``, in place (recursively; the batch and the rows share one
    layout, and keys that ``info`` lacks are left out)."""
    for k, v in rows.items():
        if k not in info:
            continue
        if isinstance(v, Mapping):
            put_rows(info[k], v, idx)
        else:
            info[k][idx] = v


def _full(values: np.ndarray, idx: np.ndarray, n: int) -> np.ndarray:
    """An ``n``-row array holding ``values`` at rows ``idx``: zeros (False, None) elsewhere."""
    if values.dtype == object:
        full = np.full((n, *values.shape[1:]), None, dtype=object)
    else:
        full = np.zeros((n, *values.shape[1:]), dtype=values.dtype)
    full[idx] = values
    return full


def scatter_rows(rows: Mapping[str, Any], idx: np.ndarray, n: int) -> dict[str, Any]:
    """A batched info of ``n`` rows holding the rows' infos ``rows`` (``len(idx)`` rows, masks
    included) at ``idx``: what ``SyncVectorEnv`` gives when only the sub-envs ``idx`` report
    (zeros, False or None and masks False elsewhere; a key none of them reports is left out)."""
    out: dict[str, Any] = {}
    for key, value in rows.items():
        mask = rows.get(f"_{key}") if not key.startswith("_") else None
        if mask is not None and not np.any(mask):  # no row reports it: left out, mask too
            continue
        if key.startswith("_") and key[1:] in rows and not np.any(value):
            continue
        if isinstance(value, Mapping):
            out[key] = scatter_rows(value, idx, n)
        else:
            out[key] = _full(np.asarray(value), idx, n)
    return out


def stack_rows(infos: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """The batched info of the single envs' infos ``infos`` (one per row), with masks: each
    key's values stacked (tuples become rows of an array), where only some rows report a key
    zeros elsewhere and its mask False there. The native env's looped mode assembles its infos
    with it (the layout of the batched mode)."""
    n = len(infos)
    keys: dict[str, None] = {}
    for inf in infos:
        keys.update(dict.fromkeys(inf))
    out: dict[str, Any] = {}
    for key in keys:
        have = [i for i, inf in enumerate(infos) if key in inf]
        mask = np.zeros(n, dtype=bool)
        mask[have] = True
        first = infos[have[0]][key]
        if isinstance(first, Mapping):
            sub = stack_rows([infos[i][key] for i in have])
            out[key] = sub if len(have) == n else scatter_rows(sub, np.array(have), n)
        else:
            values = np.array([infos[i][key] for i in have])
            out[key] = values if len(have) == n else _full(values, np.array(have), n)
        out[f"_{key}"] = mask
    return out


def final_infos(obs: np.ndarray, info: Mapping[str, Any], done: np.ndarray) -> dict[str, Any]:
    """``final_obs``, ``final_info`` and their masks of a ``SAME_STEP`` step whose rows ``done``
    ended: ``final_obs[i]`` the last observation of row ``i`` (``None`` where not done),
    ``final_info`` the step's info (with masks) of those rows, zeros and masks False elsewhere."""
    n = done.shape[0]
    idx = np.flatnonzero(done)
    final_obs = np.full(n, None, dtype=object)
    for i in idx.tolist():
        final_obs[i] = obs[i].copy()
    return {
        "final_obs": final_obs,
        "_final_obs": done.copy(),
        "final_info": scatter_rows(take_rows(info, idx), idx, n),
        "_final_info": done.copy(),
    }
