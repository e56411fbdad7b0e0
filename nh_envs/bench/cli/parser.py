"""The ``nh-envs`` argument parser: one subcommand per module ``cmd_<name>``."""

from __future__ import annotations

import argparse

from . import (
    cmd_bench,
    cmd_compare,
    cmd_eval,
    cmd_export,
    cmd_list,
    cmd_play,
    cmd_sweep,
    cmd_train,
    cmd_tune,
)
from .arguments import ArgumentParser
from .errors import EPILOG

__all__ = ["COMMANDS", "build_parser"]

#: subcommand -> its module (``HELP``, ``DESCRIPTION``, ``add_arguments``, ``run``)
COMMANDS = {
    "list": cmd_list,
    "eval": cmd_eval,
    "bench": cmd_bench,
    "compare": cmd_compare,
    "play": cmd_play,
    "export": cmd_export,
    "sweep": cmd_sweep,  # Ray Tune, through the agents package (nh-envs[rl,ray])
    "tune": cmd_tune,  # a baseline's gains, Optuna TPE (nh-envs[tune])
}
#: every parser's help ends in the exit statuses (EPILOG), its lines kept
_FORMAT = argparse.RawDescriptionHelpFormatter


def build_parser() -> argparse.ArgumentParser:
    p = ArgumentParser(
        prog="nh-envs",
        description="nh-envs: nonholonomic robot environments, baselines and benchmarks.",
        epilog=EPILOG,
        formatter_class=_FORMAT,
    )
    sub = p.add_subparsers(
        dest="command", metavar="{list,eval,bench,compare,play,export,sweep,tune,train}"
    )
    sub.required = True
    for name, mod in COMMANDS.items():
        sp = sub.add_parser(
            name, help=mod.HELP, description=mod.DESCRIPTION, epilog=EPILOG, formatter_class=_FORMAT
        )
        mod.add_arguments(sp)
    # ``train`` is dispatched before parsing (its arguments are the trainer's own)
    sub.add_parser("train", help=cmd_train.HELP, add_help=False, description=cmd_train.DESCRIPTION)
    return p
