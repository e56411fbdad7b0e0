"""``nh-envs``: list, eval, bench, compare, play and train (``nh-envs <command> --help``).

* ``nh-envs list``: env ids, the installed policies (baselines, shipped agents, third-party
  packages) and the suites.
* ``nh-envs eval --policy NAME|PATH --env ID [--env-kwargs JSON] [--episodes N] [--seed S]``:
  a metrics table (or ``--json``).
* ``nh-envs bench --suite default --policies all --out results/ [--overwrite]``: the
  leaderboard (CSV, Markdown, PNG plots, run.json).
* ``nh-envs compare RUN SNAPSHOT [--rtol R] [--atol A]``: two bench outputs cell by cell
  (exit 0 within tolerance, 1 not; docs/reproducibility.md).
* ``nh-envs play --policy ... --env ... [--video out.gif|out.mp4]``: render one episode.
* ``nh-envs tune --policy NAME --budget-cpu-min M --out DIR``: a baseline's gains, Optuna TPE on
  the tuning seeds (needs ``pip install 'nh-envs[tune]'``).
* ``nh-envs train ...``: the agents package's trainer (needs ``pip install 'nh-envs[rl]'``).

One module per command (``cmd_list`` ... ``cmd_train``). Every failure prints one ``error: ...``
line on stderr and exits non-zero, never a traceback (:mod:`.errors`: 1 the command could not
finish, 2 invalid input, 130 interrupted; ``NH_ENVS_DEBUG=1`` shows the traceback instead).
``--out`` is checked before any work: a file, an unwritable place or a non-empty directory
(without ``--overwrite``) is refused, and ``--overwrite`` replaces only the command's own files.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence

from .cmd_train import run_train
from .errors import CLIError, report
from .parser import COMMANDS, build_parser

__all__ = ["main", "build_parser", "CLIError"]


def _run(argv: list[str]) -> int:
    if argv and argv[0] == "train":
        return run_train(argv[1:])
    args = build_parser().parse_args(argv)
    return int(COMMANDS[args.command].run(args, argv))


def main(argv: Sequence[str] | None = None) -> int:
    """The console script ``nh-envs``; returns the exit status (it never raises, unless
    ``NH_ENVS_DEBUG`` is set)."""
    args = list(sys.argv[1:] if argv is None else argv)
    return report(lambda: _run(args))
