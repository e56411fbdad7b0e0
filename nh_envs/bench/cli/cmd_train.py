"""``nh-envs train``: the trainer of the installed policy package that has one (the agents
package's, through its entry point; it needs ``pip install 'nh-envs[rl]'``)."""

from __future__ import annotations

from collections.abc import Sequence

from .errors import EXIT_FAILURE, CLIError

HELP = "train an agent (agents package; needs nh-envs[rl])"
DESCRIPTION = "Delegates to the agents package's trainer; run nh-envs train --help."
_RL_HINT = "pip install 'nh-envs[rl]'"


def run_train(rest: Sequence[str]) -> int:
    """``nh-envs train REST``: every argument goes to the trainer, ``--help`` included; its
    errors are reported by ``nh_envs.bench.cli.main`` as every command's are."""
    from ..policies import find_hook

    _, train, notes = find_hook("train")
    if train is not None:
        return int(train(list(rest)) or 0)
    why = "; ".join(notes) or "no installed policy package declares train"
    raise CLIError(
        f"nh-envs train: the agents package is not available ({why}); {_RL_HINT}", EXIT_FAILURE
    )
