"""The ``policy`` entry of an agent card: the SB3 policy class, its constructor arguments and
its observation and action spaces, as plain JSON (agents/files/safe_format.py writes and reads it).

Class-valued arguments (activation, features extractor, optimizer) are stored by name and must
come from a fixed list, so reading a card never imports or builds anything it names freely.
"""

from __future__ import annotations

import inspect
from typing import Any

from nh_envs.validation import InvalidTypeError, boolean, choice, integer, is_real, known_keys, real

from ..training.algorithms import algo_class

__all__ = [
    "CLASS_ARGS",
    "REBUILT",
    "SPACE_DTYPES",
    "check_policy_entry",
    "is_json_value",
    "kwarg_names",
    "policy_class",
]

#: the class-valued constructor arguments: module, and the class names a card may give
CLASS_ARGS: dict[str, tuple[str, tuple[str, ...]]] = {
    "activation_fn": (
        "torch.nn",
        ("Tanh", "ReLU", "ELU", "LeakyReLU", "GELU", "SiLU", "Sigmoid", "Softplus", "Identity"),
    ),
    "features_extractor_class": ("stable_baselines3.common.torch_layers", ("FlattenExtractor",)),
    "optimizer_class": ("torch.optim", ("Adam", "AdamW", "SGD", "RMSprop")),
}
#: constructor arguments the loader makes itself (not in the card's kwargs)
REBUILT = ("self", "observation_space", "action_space", "lr_schedule")
_MAYBE_BOOL = ("use_sde", "ortho_init", "normalize_images", "share_features_extractor")
_MAYBE_NONE_BOOL = ("squash_output", "full_std", "use_expln")  # ActorCriticPolicy: None if no SDE
SPACE_DTYPES = ("float32", "float64")


def policy_class(algo: str) -> Any:
    """The SB3 policy class of an algorithm id: its ``MlpPolicy`` (what nh-envs trains)."""
    return algo_class(algo).policy_aliases["MlpPolicy"]


def kwarg_names(cls: Any) -> list[str]:
    return [p for p in inspect.signature(cls.__init__).parameters if p not in REBUILT]


def _layers(name: str, value: Any) -> None:
    if not isinstance(value, list):
        raise InvalidTypeError(f"{name} must be a list of layer widths, got {value!r}")
    for i, n in enumerate(value):
        integer(f"{name}[{i}]", n, lo=1)


def _check_kwarg(name: str, key: str, value: Any) -> None:
    label = f"{name}.{key}"
    if key in CLASS_ARGS:
        choice(label, value, CLASS_ARGS[key][1])
    elif key == "net_arch":
        if isinstance(value, dict):
            for part, widths in value.items():
                _layers(f"{label}.{part}", widths)
        else:
            _layers(label, value)
    elif key in _MAYBE_BOOL or (key in _MAYBE_NONE_BOOL and value is not None):
        boolean(label, value)
    elif key in ("log_std_init", "clip_mean"):
        real(label, value)
    elif key == "n_critics":
        integer(label, value, lo=1)
    elif key.endswith("_kwargs"):
        if not (isinstance(value, dict) and is_json_value(value)):
            raise InvalidTypeError(f"{label} must be a JSON object of numbers, got {value!r}")
    elif not is_json_value(value):
        raise InvalidTypeError(f"{label} must be a JSON value, got {value!r}")


def _check_space(name: str, value: Any) -> None:
    sp = known_keys(name, value, ("type", "shape", "dtype", "low", "high"))
    for key in ("type", "shape", "dtype", "low", "high"):
        if key not in sp:
            raise ValueError(f"{name} needs {key!r}")
    choice(f"{name}.type", sp["type"], ("Box",))
    if not isinstance(sp["shape"], list) or not sp["shape"]:
        raise InvalidTypeError(f"{name}.shape must be a list of sizes, got {sp['shape']!r}")
    size = 1
    for i, n in enumerate(sp["shape"]):
        size *= integer(f"{name}.shape[{i}]", n, lo=1)
    choice(f"{name}.dtype", sp["dtype"], SPACE_DTYPES)
    for key in ("low", "high"):
        bound = sp[key]
        if not isinstance(bound, list) or len(bound) != size:
            raise InvalidTypeError(
                f"{name}.{key} must be a list of {size} numbers ('inf', '-inf' for no bound), "
                f"got {bound!r}"
            )
        for i, x in enumerate(bound):
            if x not in ("inf", "-inf"):
                real(f"{name}.{key}[{i}]", x)


def check_policy_entry(name: str, entry: Any, algo: str) -> None:
    """Check the card's ``policy`` entry (module docstring); a ``ValueError`` names the field."""
    pe = known_keys(name, entry, ("class", "kwargs", "observation_space", "action_space"))
    for key in ("class", "kwargs", "observation_space", "action_space"):
        if key not in pe:
            raise ValueError(f"{name} needs {key!r}")
    cls = policy_class(algo)
    choice(f"{name}.class", pe["class"], (cls.__name__,))
    kwargs = known_keys(f"{name}.kwargs", pe["kwargs"], kwarg_names(cls))
    for key, value in kwargs.items():
        _check_kwarg(f"{name}.kwargs", key, value)
    _check_space(f"{name}.observation_space", pe["observation_space"])
    _check_space(f"{name}.action_space", pe["action_space"])


def is_json_value(value: Any) -> bool:
    """A JSON value: None, a bool, a finite or infinite number, a string, or lists and
    string-keyed dicts of them (what a card may hold)."""
    if value is None or isinstance(value, (bool, str)) or is_real(value):
        return True
    if isinstance(value, (list, tuple)):
        return all(is_json_value(v) for v in value)
    if isinstance(value, dict):
        return all(isinstance(k, str) and is_json_value(v) for k, v in value.items())
    return False
