"""``nh-envs export SRC --out DIR``: a trusted pickle-based SB3 agent to the safe agent format.

The installed policy package that converts (the ``agents`` entry point: its ``export`` hook)
unpickles SRC's ``model.zip`` and ``vecnormalize.pkl`` once, writes ``DIR`` in the safe format
(weights as safetensors, the architecture in ``card.json``, statistics as ``.npz``: loading it
runs no code) and checks that the exported agent acts exactly as SRC.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence

from .common import CLIError

HELP = "convert a trusted SB3 agent (model.zip, vecnormalize.pkl) to the safe format"
DESCRIPTION = (
    "Convert a stable-baselines3 model directory (model.zip [+ vecnormalize.pkl] [+ card.json]) "
    "to the safe agent format (model.safetensors, obs_normalization.npz, card.json). "
    "WARNING: this UNPICKLES SRC, and unpickling runs any code the file holds (arbitrary code "
    "execution): only run it on files you trust. The exported directory loads without "
    "unpickling anything."
)


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("src", help="the trusted SB3 model directory (or its model.zip)")
    p.add_argument("--out", required=True, help="the agent directory to write")
    p.add_argument("--overwrite", action="store_true", help="replace an agent already in --out")
    p.add_argument(
        "--env",
        default=None,
        help="the env id the model was trained on (needed only when SRC has no card.json)",
    )


def run(args: argparse.Namespace, argv: Sequence[str]) -> int:
    from ..policies import find_hook

    prov, export, _ = find_hook("export")
    if prov is None:
        raise CLIError("no installed policy package exports agents (install nh-envs[rl])")
    ok, note = prov.status()
    if not ok:
        raise CLIError(f"nh-envs export needs the {prov.group} package: {note}")
    out = export(args.src, args.out, overwrite=args.overwrite, env_id=args.env)
    print(f"wrote {out}/ in the safe format (exported from {args.src})")
    return 0
