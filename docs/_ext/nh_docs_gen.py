"""Pages of the documentation site generated from the code at build time.

Sphinx runs :func:`generate` on ``builder-inited`` (``docs/conf.py``); ``python
docs/_ext/nh_docs_gen.py OUT`` writes the same pages into ``OUT`` (``tests/test_docs.py``).
Nothing here is a list of names: every page is discovered from the code, so a new env id, module,
CLI subcommand, baseline or shipped agent appears on the site without an edit here.

* ``envs/<id>.md``: one page per registered ``nh_envs/`` id (the gym registry), with its spaces,
  observation names, every env kwarg (:func:`env_kwarg_rows`), reward, termination and failure
  contract.
* ``api/<module>.md``: one page per public module of ``nh_envs``, ``baselines`` and ``agents``
  (``pkgutil.walk_packages``; private modules and deprecated aliases are left out).
* ``_generated/cli.md``: the ``--help`` of every subcommand of the ``nh-envs`` parser.
* ``_generated/baselines.md``, ``_generated/agents.md``: the registered baselines with their
  gains (defaults from the gains dataclass) and the shipped agents with their cards.
* ``_generated/env_index.md``, ``_generated/env_kwargs.md``: the table of ids and of kwargs.
"""

from __future__ import annotations

import contextlib
import dataclasses
import importlib
import io
import json
import math
import os
import pkgutil
import re
import sys
import warnings
from pathlib import Path
from typing import Any

from nh_docs_common import (
    ROOT,
    _docstring,
    _import_first,
    _md,
    _rst,
    _table,
    env_ids,
    slug,
)
from nh_docs_envs import (
    _docstring_section,
    _field_comments,
    env_index,
    env_kwarg_rows,
    env_kwargs_table,
    env_page,
)
from nh_docs_rst import DocstringDebt, rst_problems

__all__ = [
    "env_ids",
    "env_kwarg_rows",
    "env_page",
    "generate",
    "public_modules",
    "rst_problems",
    "setup",
    "slug",
]

#: the packages whose public modules get an API page
API_PACKAGES = ("nh_envs", "baselines", "agents")
#: generated directories and files (relative to the docs source dir; all git-ignored)
GENERATED = ("envs", "api", "_generated")


# -- API pages --------------------------------------------------------------------------------
def public_modules() -> list[str]:
    """Every public, non-deprecated module of :data:`API_PACKAGES` (importable; a module whose
    import warns DeprecationWarning is an alias left by a move and is not documented twice)."""
    if str(ROOT) not in sys.path:
        sys.path.insert(0, str(ROOT))
    out: list[str] = []
    for pkg_name in API_PACKAGES:
        pkg = importlib.import_module(pkg_name)
        out.append(pkg_name)
        for info in pkgutil.walk_packages(pkg.__path__, prefix=pkg_name + "."):
            parts = info.name.split(".")
            if any(p.startswith("_") for p in parts):
                continue
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                importlib.import_module(info.name)
            if any(
                issubclass(w.category, DeprecationWarning) and info.name in str(w.message)
                for w in caught
            ):
                continue
            out.append(info.name)
    return out


def api_page(module: str) -> str:
    """The page of one module: its members only (``:ignore-module-all:``: a package's
    re-exports are documented once, where they are defined)."""
    return (
        f"# `{module}`\n\n"
        "```{eval-rst}\n"
        f".. automodule:: {module}\n"
        "   :members:\n"
        "   :show-inheritance:\n"
        "   :ignore-module-all:\n"
        "```\n"
    )


# -- CLI, baselines, agents -------------------------------------------------------------------
def _subcommands(parser: Any) -> dict[str, Any]:
    import argparse

    for action in parser._actions:  # argparse keeps subparsers here
        if isinstance(action, argparse._SubParsersAction):
            return dict(action.choices)
    return {}


def cli_page() -> str:
    """Every subcommand of the ``nh-envs`` parser with its ``--help``."""
    cli = importlib.import_module("nh_envs.bench.cli.parser")
    old = os.environ.get("COLUMNS")
    os.environ["COLUMNS"] = "100"
    try:
        parser = cli.build_parser()
        out = ["## `nh-envs`", "", "```text", parser.format_help().rstrip(), "```", ""]
        for name, sub in _subcommands(parser).items():
            text = sub.format_help().rstrip()
            if name == "train":  # dispatched before parsing: its help is the trainer's own
                text = _train_help() or text
            out += [f"## `nh-envs {name}`", "", "```text", text, "```", ""]
    finally:
        if old is None:
            os.environ.pop("COLUMNS", None)
        else:
            os.environ["COLUMNS"] = old
    return "\n".join(out)


def _train_help() -> str:
    """``nh-envs train --help``, as the installed trainer prints it."""
    try:
        from nh_envs.bench.cli import main
    except ImportError:
        return ""
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf), contextlib.suppress(SystemExit):
        main(["train", "--help"])
    return buf.getvalue().rstrip()


#: the committed leaderboard snapshot (docs/results/, written by make bench)
LEADERBOARD_CSV = ROOT / "docs" / "results" / "leaderboard.csv"


def best_rows(policy: str) -> list[str]:
    """The scenarios of the committed leaderboard where ``policy`` ranks first (ties included),
    read from ``docs/results/leaderboard.csv``; [] without a snapshot."""
    import csv

    if not LEADERBOARD_CSV.is_file():
        return []
    with LEADERBOARD_CSV.open(encoding="utf-8", newline="") as f:
        rows = list(csv.DictReader(f))
    best: dict[str, float] = {}
    for r in rows:
        if r.get("rank"):
            best[r["scenario"]] = min(best.get(r["scenario"], math.inf), float(r["rank"]))
    return [
        r["scenario"]
        for r in rows
        if r["policy"] == policy and r.get("rank") and float(r["rank"]) == best[r["scenario"]]
    ]


def _shines(policy: str) -> list[str]:
    rows = best_rows(policy)
    if not rows:
        return ["Best on no row of the committed leaderboard ([Results](results.md)).", ""]
    return [
        "Best on the rows of the committed leaderboard ([Results](results.md)): "
        + ", ".join(f"`{r}`" for r in rows)
        + ".",
        "",
    ]


def baselines_page() -> str:
    """The registered baselines: class, tasks, observation and the gains with their defaults."""
    import baselines

    out = []
    for name in sorted(baselines.BASELINES):
        cls = baselines.BASELINES[name]
        first = _md(_docstring(cls).split("\n\n")[0])
        out += [
            f"### `{name}`",
            "",
            f"{{py:class}}`{cls.__module__}.{cls.__qualname__}`: {first}",
            "",
            f"Tasks: {', '.join(f'`{t}`' for t in cls.tasks)}; observation: "
            f"`{cls.observation_mode}`.",
            "",
            *_shines(name),
        ]
        gains = getattr(cls, "Gains", None)
        if gains is not None and dataclasses.is_dataclass(gains):
            comments = _field_comments(gains)
            rows = []
            for f in dataclasses.fields(gains):
                if f.default is not dataclasses.MISSING:
                    d = repr(f.default)
                elif f.default_factory is not dataclasses.MISSING:
                    d = repr(f.default_factory())
                else:
                    d = "required"
                rows.append([f"`{f.name}`", f"`{d}`", comments.get(f.name, "")])
            out += [
                f"Gains ({{py:class}}`{gains.__module__}.{gains.__qualname__}`): "
                + _md(_docstring(gains).split("\n\n")[0]),
                "",
                _table(["gain", "default", "meaning"], rows),
            ]
    return "\n".join(out)


def agents_page() -> str:
    """The shipped agents, each from its ``card.json``."""
    load = _import_first("agents.files.load", "agents.load")
    out = []
    rows = []
    for name, path in load.shipped().items():
        card = json.loads((path / "card.json").read_text(encoding="utf-8"))
        seeds = card.get("seeds")
        rows.append(
            [
                f"`{name}`",
                card.get("algo", ""),
                f"`{card.get('env_id', '')}`",
                card.get("timesteps", ""),
                f"`{card.get('config_file', '')}`",
                len(seeds) if isinstance(seeds, (list, dict)) else 1,
                card.get("shipped_seed", card.get("seed", "")),
                f"{card['cpu_time_s'] / 60:.1f}" if "cpu_time_s" in card else "",
            ]
        )
    out += [
        _table(
            [
                "agent",
                "algorithm",
                "env",
                "timesteps",
                "config",
                "seeds trained",
                "shipped seed",
                "CPU-min (shipped seed)",
            ],
            rows,
        ),
        "",
    ]
    for name, path in load.shipped().items():
        card = json.loads((path / "card.json").read_text(encoding="utf-8"))
        out += [f"### `{name}`", "", f"Made by: `{card.get('command', '')}`", "", *_shines(name)]
        if card.get("residual"):
            out += [f"Residual on: `{json.dumps(card['residual'], sort_keys=True)}`", ""]
        final = card.get("final_eval") or {}
        if final:
            out += [
                "Final evaluation on the card's scenarios (`rmse_pos_ss` [m]):",
                "",
                _table(
                    ["scenario", "rmse_pos_ss", "failed"],
                    [
                        [s, f"{m.get('rmse_pos_ss', float('nan')):.3g}", m.get("failed", "")]
                        for s, m in final.items()
                    ],
                ),
            ]
    return "\n".join(out)


def failure_contract() -> str:
    """The env's failure contract, from the ``NonholonomicEnv`` docstring (its ``Episode``
    paragraph), and the step module's docstring."""
    env_mod = _import_first("nh_envs.sim.env", "nh_envs.env")
    step = _import_first("nh_envs.sim.step", "nh_envs.step")
    return (
        _rst(_docstring_section(_docstring(env_mod.NonholonomicEnv), "**Episode**"))
        + "\n"
        + f"From {{py:mod}}`{step.__name__}`:\n\n"
        + _rst(_docstring(step))
    )


def exit_codes() -> str:
    """The CLI's error reporting and exit statuses, from ``nh_envs.bench.cli.errors``."""
    errors = importlib.import_module("nh_envs.bench.cli.errors")
    return _rst(_docstring(errors)) + "\n```text\n" + errors.EPILOG.rstrip() + "\n```\n"


def validation_doc() -> str:
    """The shared validation module's docstring."""
    val = _import_first("nh_envs.sim.validation", "nh_envs.validation")
    return f"From {{py:mod}}`{val.__name__}`:\n\n" + _rst(_docstring(val))


def api_index() -> str:
    """A table of every public module and the first line of its docstring."""
    rows = []
    for m in public_modules():
        doc = _docstring(importlib.import_module(m)).split("\n\n")[0]
        rows.append([f"[`{m}`](api/{m}.md)", _md(doc)])
    return _table(["module", "what it holds"], rows)


def more_pages(src: Path) -> str:
    """A toctree of the top-level pages that ``index.md``'s toctrees do not list (a page added to
    ``docs/`` appears on the site without an edit of the index)."""
    index = (src / "index.md").read_text(encoding="utf-8")
    listed: set[str] = set()
    for block in re.findall(r"```\{toctree\}\n(.*?)```", index, flags=re.S):
        listed |= {ln.strip() for ln in block.splitlines() if ln.strip() and not ln.startswith(":")}
    others = sorted(p.stem for p in src.glob("*.md") if p.stem not in listed | {"index"})
    if not others:
        return ""
    return "```{toctree}\n:caption: More pages\n:maxdepth: 1\n\n" + "\n".join(others) + "\n```\n"


def _save_png(fig: Any, path: Path) -> None:
    """Write a matplotlib figure to ``path`` as PNG, only on change (no timestamp metadata, so
    an unchanged figure leaves the file, and Sphinx's rebuild, alone); closes the figure."""
    import matplotlib.pyplot as plt

    path.parent.mkdir(parents=True, exist_ok=True)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90, metadata={"Software": None})
    plt.close(fig)
    if not path.is_file() or path.read_bytes() != buf.getvalue():
        path.write_bytes(buf.getvalue())


def references_figure(path: Path, duration: float | None = None) -> list[str]:
    """A figure of every built-in reference (the registry, default parameters, from 0 to
    ``duration`` s, by default ``nh_envs/Tracking-v0``'s) written to ``path``; returns the names
    drawn."""
    import matplotlib

    matplotlib.use("Agg")
    import gymnasium as gym
    import matplotlib.pyplot as plt
    import numpy as np

    registry = _import_first("nh_envs.sim.references.registry", "nh_envs.references.registry")
    if duration is None:
        duration = float(gym.spec("nh_envs/Tracking-v0").kwargs.get("duration", 20.0))
    names = list(registry.REFERENCES)
    cols = 4
    rows = -(-len(names) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(3 * cols, 3 * rows), squeeze=False)
    t = np.linspace(0.0, duration, 1001)
    for ax, name in zip(axes.flat, names, strict=False):
        x, y = registry.make_reference(name).position(t, np)
        ax.plot(x, y, lw=1.5)
        ax.plot(x[:1], y[:1], "o", ms=4)
        ax.set_title(f"{name}", fontsize=10)
        ax.set_aspect("equal", adjustable="datalim")
        ax.tick_params(labelsize=7)
    for ax in list(axes.flat)[len(names) :]:
        ax.axis("off")
    fig.suptitle(f"Built-in references, default parameters, t = 0-{duration:g} s (dot: start)")
    fig.tight_layout()
    _save_png(fig, path)
    return names


def frames_figure(path: Path, robot: str = "fierro_lewis") -> None:
    """The frame conventions of docs/models.md ("Conventions") drawn to scale for a preset (its
    half track ``b``, wheel radius ``r`` and centre-of-mass offset ``a``), written to ``path``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    from matplotlib.patches import Arc, Polygon

    params = _import_first("nh_envs.params")
    p = params.get_robot(robot)
    b, r, a = p.half_track, p.wheel_radius, p.com_offset
    x0, y0, th = 1.2 * b, 0.9 * b, 0.5  # an arbitrary pose (x, y, theta) of P0
    c, s = math.cos(th), math.sin(th)

    def world(u: float, w: float) -> tuple[float, float]:  # body (u, w) at P0 -> world (x, y)
        return x0 + c * u - s * w, y0 + s * u + c * w

    fig, ax = plt.subplots(figsize=(6.4, 5.2))
    kw = {"head_width": 0.04 * b, "length_includes_head": True}
    for dx, dy, name in ((1, 0, "x"), (0, 1, "y")):  # world frame
        ax.arrow(0, 0, 0.6 * b * dx, 0.6 * b * dy, color="0.4", **kw)
        ax.annotate(name, (0.66 * b * dx, 0.66 * b * dy), color="0.4", ha="center", va="center")
    for side, w in (("right wheel (0, -b)", -b), ("left wheel (0, +b)", b)):
        corners = [world(du, w + dw) for du in (-r, r) for dw in (-0.05 * b, 0.05 * b)]
        ax.add_patch(Polygon(np.array(corners)[[0, 1, 3, 2]], closed=True, color="k"))
        tx, ty = world(0.0, w + np.sign(w) * 0.18 * b)
        ax.annotate(side, (tx, ty), ha="center", va="center", fontsize=8)
    ax.plot(*zip(world(0, -b), world(0, b), strict=True), color="0.6", lw=0.8)  # the axle
    for du, dw, name in ((b, 0, "u"), (0, 0.6 * b, "w")):  # body frame at P0
        (ex, ey) = world(du, dw)
        ax.arrow(x0, y0, ex - x0, ey - y0, color="C0", width=0.008 * b, **kw)
        ax.annotate(
            name, world(1.05 * du + 0.08 * b, 1.05 * dw + 0.08 * b), color="C0", ha="center"
        )
    ax.plot([x0, x0 + 0.7 * b], [y0, y0], color="0.6", ls="--", lw=0.8)
    ax.add_patch(Arc((x0, y0), 0.9 * b, 0.9 * b, theta1=0, theta2=math.degrees(th), color="C2"))
    ax.annotate("θ", (x0 + 0.5 * b * math.cos(th / 2), y0 + 0.5 * b * math.sin(th / 2)), color="C2")
    ax.plot([x0], [y0], "o", color="C0")
    ax.annotate("P0 (x, y)", world(-0.08 * b, -0.12 * b), ha="right", va="top", color="C0")
    if a > 0:
        ax.plot(*world(a, 0), "x", color="C3", ms=8, mew=2)
        ax.annotate(f"G, a = {a:g} m ahead", world(a, -0.25 * b), color="C3", va="top", fontsize=8)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(f"Frames of the {robot} preset (b = {b:g} m, r = {r:g} m), θ = {th:g} rad")
    ax.autoscale_view()
    ax.margins(0.08)
    fig.tight_layout()
    _save_png(fig, path)


# -- driver -----------------------------------------------------------------------------------
def _write(path: Path, text: str) -> None:
    """Write only on change (Sphinx then rebuilds only what changed)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    if not path.is_file() or path.read_text(encoding="utf-8") != text:
        path.write_text(text, encoding="utf-8")


def _prune(directory: Path, keep: set[str]) -> None:
    """Remove generated pages that no longer have a source (a removed id or module)."""
    if directory.is_dir():
        for p in directory.glob("*.md"):
            if p.name not in keep:
                p.unlink()


def generate(srcdir: Path | str) -> dict[str, list[str]]:
    """Write every generated page under ``srcdir``; returns what was written, by kind."""
    src = Path(srcdir)
    if str(ROOT) not in sys.path:
        sys.path.insert(0, str(ROOT))
    ids = env_ids()
    for i in ids:
        _write(src / "envs" / f"{slug(i)}.md", env_page(i))
    _prune(src / "envs", {f"{slug(i)}.md" for i in ids})
    mods = public_modules()
    for m in mods:
        _write(src / "api" / f"{m}.md", api_page(m))
    _prune(src / "api", {f"{m}.md" for m in mods})
    gen = src / "_generated"
    _write(gen / "env_index.md", env_index())
    _write(gen / "env_kwargs.md", env_kwargs_table())
    _write(gen / "cli.md", cli_page())
    _write(gen / "baselines.md", baselines_page())
    _write(gen / "agents.md", agents_page())
    _write(gen / "failure_contract.md", failure_contract())
    _write(gen / "exit_codes.md", exit_codes())
    _write(gen / "validation.md", validation_doc())
    _write(gen / "api_index.md", api_index())
    _write(gen / "more_pages.md", more_pages(src))
    references_figure(gen / "references.png")
    frames_figure(gen / "frames.png")
    return {"envs": ids, "api": mods}


def _follow_into_own_modules_only(app: Any, modname: str, fullname: str) -> str | None:
    """``viewcode-follow-imported``: the module whose source an object's "[source]" link shows,
    never one outside :data:`API_PACKAGES` (an attribute whose value is a builtin type would
    otherwise list ``builtins`` in the source index, a page viewcode cannot write)."""
    from sphinx.ext.viewcode import _get_full_modname

    real = _get_full_modname(modname, fullname)
    if real and real.split(".")[0] in API_PACKAGES:
        return real
    return modname


def setup(app: Any) -> dict[str, Any]:
    """The Sphinx extension: generate the pages before Sphinx reads the sources, and check the
    docstrings autodoc renders."""
    app.connect("builder-inited", lambda app: generate(app.srcdir))
    debt = DocstringDebt()
    app.connect("autodoc-process-docstring", debt.process, priority=600)  # after napoleon
    app.connect("build-finished", debt.finished)
    app.connect("viewcode-follow-imported", _follow_into_own_modules_only)
    return {"parallel_read_safe": False, "parallel_write_safe": True}


if __name__ == "__main__":
    written = generate(sys.argv[1] if len(sys.argv) > 1 else Path(__file__).resolve().parents[1])
    print({k: len(v) for k, v in written.items()})
