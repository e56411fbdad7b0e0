"""``nh-envs``: list, eval, bench, play and train (``nh-envs <command> --help``).

* ``nh-envs list``: env ids, the installed policies (baselines, shipped agents, third-party
  packages) and the suites.
* ``nh-envs eval --policy NAME|PATH --env ID [--env-kwargs JSON] [--episodes N] [--seed S]``:
  a metrics table (or ``--json``).
* ``nh-envs bench --suite default --policies all --out results/``: the leaderboard (CSV,
  Markdown, PNG plots, run.json).
* ``nh-envs play --policy ... --env ... [--video out.gif|out.mp4]``: render one episode.
* ``nh-envs train ...``: the agents package's trainer (needs ``pip install 'nh-envs[rl]'``).

One module per command (``cmd_list`` ... ``cmd_train``). Bad ids, kwargs, files or names print
one clear ``error:`` line and exit with status 2 (``NH_ENVS_DEBUG=1`` shows the traceback
instead).
"""

from __future__ import annotations

import os
import sys
from collections.abc import Sequence

from .cmd_train import run_train
from .common import CLIError
from .parser import COMMANDS, build_parser

__all__ = ["main", "build_parser", "CLIError"]


def _run(argv: list[str]) -> int:
    if argv and argv[0] == "train":
        return run_train(argv[1:])
    args = build_parser().parse_args(argv)
    return COMMANDS[args.command].run(args, argv)


def main(argv: Sequence[str] | None = None) -> int:
    """The console script ``nh-envs``; returns the exit status."""
    args = list(sys.argv[1:] if argv is None else argv)
    prog = "nh-envs" + (f" {args[0]}" if args and not args[0].startswith("-") else "")
    try:
        return _run(args)
    except CLIError as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return 2
    except (ValueError, TypeError, FileNotFoundError, ImportError, KeyError) as exc:
        if os.environ.get("NH_ENVS_DEBUG"):
            raise
        msg = exc.args[0] if isinstance(exc, KeyError) and exc.args else exc
        print(f"{prog}: error: {msg}", file=sys.stderr)
        return 2
