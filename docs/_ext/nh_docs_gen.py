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
import inspect
import io
import json
import os
import pkgutil
import re
import sys
import warnings
from collections.abc import Iterable
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[2]
#: the packages whose public modules get an API page
API_PACKAGES = ("nh_envs", "baselines", "agents")
#: the id prefix of nh-envs' registered environments
ENV_PREFIX = "nh_envs/"
#: generated directories and files (relative to the docs source dir; all git-ignored)
GENERATED = ("envs", "api", "_generated")


# -- small helpers --------------------------------------------------------------------------
def _import_first(*names: str) -> Any:
    """The first of the modules ``names`` that imports without a DeprecationWarning (the core
    refactor moves modules, e.g. ``nh_envs.config`` -> ``nh_envs.sim.config``, and keeps the
    old path as a deprecated alias), else the first that imports at all."""
    fallback = None
    for name in names:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                mod = importlib.import_module(name)
            except ImportError:
                continue
        if not any(issubclass(w.category, DeprecationWarning) for w in caught):
            return mod
        fallback = fallback or mod
    if fallback is None:
        raise ImportError(f"none of {names} can be imported")
    return fallback


def slug(env_id: str) -> str:
    """The page name of an env id: ``nh_envs/Tracking-v0`` -> ``Tracking-v0``."""
    return env_id.split("/", 1)[-1]


def env_ids() -> list[str]:
    """Every registered id of nh-envs, in registration order."""
    import gymnasium as gym

    import nh_envs  # noqa: F401  (registers the ids)

    return [i for i in gym.registry if i.startswith(ENV_PREFIX)]


def _cell(text: Any) -> str:
    """A Markdown table cell: one line, pipes escaped."""
    s = " ".join(str(text).split())
    return s.replace("|", "\\|")


def _code(value: Any) -> str:
    return "`" + _cell(repr(value) if not isinstance(value, str) else repr(value)) + "`"


def _table(header: Iterable[str], rows: Iterable[Iterable[Any]]) -> str:
    header = list(header)
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(_cell(c) for c in row) + " |" for row in rows]
    return "\n".join(out) + "\n"


def _docstring(obj: Any) -> str:
    return inspect.cleandoc(obj.__doc__ or "")


def _md(text: str) -> str:
    """Inline reStructuredText of a docstring as MyST Markdown: ``:role:`x``` -> ``{py:role}`x```,
    double backquotes -> single ones."""
    text = re.sub(r":(?:py:)?(\w+):`([^`]+)`", r"{py:\1}`\2`", text)
    return re.sub(r"``([^`]+)``", r"`\1`", text)


def _rst(text: str) -> str:
    """reStructuredText (a docstring) inside a MyST page; shown verbatim if it is not valid
    (its module's API page lists it in docs/docstring_debt.txt)."""
    text = text.strip()
    if rst_problems(text):
        return "```text\n" + text + "\n```\n"
    return "```{eval-rst}\n" + text + "\n```\n"


# -- the env kwargs: the one place the integrator adapts ------------------------------------
#: meanings of the kwargs that have no EnvConfig field comment; used only while the core has
#: no kwarg list with meanings (the core refactor gives ENV_KWARGS name/type/default/meaning,
#: and then this table is not read)
_FALLBACK_MEANINGS = {
    "plant": '"rigid", "flexible" (with epsilon=, grip=) or "pymunk" (with grip=, obstacles=, arena=)',
    "robot": "a preset name (nh_envs.PRESETS) or a RobotParams: the nominal robot controllers believe",
    "reference": "a built-in reference name or a Reference/Path; its own kwargs are passed flat (radius=, speed=, seed= ...)",
    "target": "parking: the target pose (x [m], y [m], θ [rad])",
    "path_speed": "path following: the desired speed [m/s], or (v0, v1) ramped over the episode",
    "noise": 'Gaussian measurement noise {"pose": σ, "wheel_speeds": σ}',
    "observation": '"task" (for RL: invariant to the robot\'s placement) or "measurement" (for controllers)',
    "epsilon": "flexible plant: the slip parameter ε >= 0 (ε = 0 is the rigid plant)",
    "grip": "flexible and pymunk plants: the friction coefficient µ_f of the tyre-ground contact",
    "obstacles": 'pymunk plant: [{"type": "circle", "center": [x, y], "radius": r}, {"type": "box", ...}]',
    "arena": "pymunk plant: half-size of the walled square [m]",
    "collision_terminates": "pymunk plant: whether a collision ends the episode (None: parking only)",
    "randomize": "per-episode domain randomisation (nh_envs.randomization)",
    "render_mode": '"rgb_array" or "human"',
    "mismatch": 'factors on the true robot, e.g. {"mass": 1.5, "inertia": 1.5}',
    "disturbance": 'None, "noise", or {"kind": "sinusoid", "amplitude": [...], "frequency": [...]}',
}


def _field_comments(cls: type) -> dict[str, str]:
    """``name -> trailing comment`` of the fields of a dataclass, read from its source (a comment
    on its own line just above a field counts too)."""
    try:
        src = inspect.getsource(cls)
    except (OSError, TypeError):
        return {}
    out: dict[str, str] = {}
    pending: list[str] = []
    for line in src.splitlines():
        s = line.strip()
        if s.startswith("#"):
            pending.append(s.lstrip("#").strip())
            continue
        m = re.match(r"(\w+)\s*:[^=#]*(?:=[^#]*)?(?:#\s*(.*))?$", s)
        if m and not s.startswith(("def ", "return", "raise", "if ", "for ")):
            comment = m.group(2) or " ".join(pending)
            if comment:
                out.setdefault(m.group(1), comment.strip())
        pending = []
    return out


def env_kwarg_rows() -> list[tuple[str, str, str, str]]:
    """Every env kwarg as ``(name, type, default, meaning)``: THE function to adapt when the
    env's kwarg list changes shape.

    1. If the config module's ``ENV_KWARGS`` holds objects (spec values with ``name`` and
       ``type``/``default``/``meaning`` or ``doc``/``description``/``help`` attributes, or
       mappings with those keys), they are read as they are.
    2. Otherwise (today: a tuple of names) the type and default come from the signature of
       ``NonholonomicEnv.__init__`` and the meaning from the comment of the ``EnvConfig`` field of
       the same name, else from :data:`_FALLBACK_MEANINGS`.
    """
    config = _import_first("nh_envs.sim.config", "nh_envs.config")
    env_mod = _import_first("nh_envs.sim.env", "nh_envs.env")
    kwargs = config.ENV_KWARGS

    def get(obj: Any, *names: str) -> Any:
        for n in names:
            if isinstance(obj, dict) and n in obj:
                return obj[n]
            if hasattr(obj, n):
                return getattr(obj, n)
        return None

    rows: list[tuple[str, str, str, str]] = []
    if any(not isinstance(k, str) for k in kwargs):
        for spec in kwargs:
            name = spec if isinstance(spec, str) else get(spec, "name")
            typ = get(spec, "type", "annotation", "kind")
            typ = getattr(typ, "__name__", typ)
            default = get(spec, "default")
            meaning = get(spec, "meaning", "doc", "description", "help") or ""
            rows.append((str(name), "" if typ is None else str(typ), repr(default), str(meaning)))
        return rows
    sig = inspect.signature(env_mod.NonholonomicEnv.__init__)
    comments = _field_comments(config.EnvConfig)
    for name in kwargs:
        p = sig.parameters.get(name)
        typ = "" if p is None or p.annotation is p.empty else str(p.annotation)
        default = "" if p is None or p.default is p.empty else repr(p.default)
        meaning = comments.get(name) or _FALLBACK_MEANINGS.get(name, "")
        rows.append((name, typ, default, meaning))
    return rows


# -- env pages --------------------------------------------------------------------------------
def _docstring_section(text: str, title: str) -> str:
    """The paragraph(s) of an RST docstring from ``title`` (the start of a line) to the next
    paragraph that starts flush left with another heading-like word, or ''."""
    lines = text.splitlines()
    out: list[str] = []
    on = False
    for line in lines:
        if line.startswith(title):
            on = True
        elif on and line and not line.startswith(" ") and out and out[-1] == "":
            if re.match(r"^(\*\*\w|[A-Z][\w ]*(\(|$))", line) and not line.startswith(title):
                break
        if on:
            out.append(line)
    return "\n".join(out).strip()


def env_page(env_id: str) -> str:
    """The Markdown page of one registered id (the env is built with its defaults)."""
    import gymnasium as gym

    spec = gym.spec(env_id)
    env = gym.make(env_id)
    try:
        u = env.unwrapped
        task = u.task
        env_cls = type(u)
        obs_names = list(u.observation_names)
        meas_names = list(getattr(u, "measurement_names", ()))
        lines = [f"# `{env_id}`", ""]
        doc = _md(_docstring(type(task)).split("\n\n")[0])
        lines += [f"**Task** `{task.name}`: {doc}", ""]
        lines += [
            _table(
                ["", ""],
                [
                    ["entry point", f"`{spec.entry_point}`"],
                    ["vector entry point", f"`{spec.vector_entry_point}`"],
                    ["plant", f"`{u.config.plant}`"],
                    ["nominal robot", f"`{u.nominal_robot.name}`"],
                    ["control period dt", f"{u.config.dt:g} s"],
                    [
                        "duration (truncation)",
                        f"{u.config.duration:g} s = {u.config.max_steps} steps",
                    ],
                    ["action space", f"`{env.action_space}`"],
                    ["observation space (`task`)", f"`{env.observation_space}`"],
                ],
            ),
            "",
            "```python",
            "import gymnasium as gym",
            "import nh_envs",
            "",
            f'env = gym.make("{env_id}")',
            "```",
            "",
            "## Registered kwargs",
            "",
            "The values this id passes to the env (any of them can be overridden in `gym.make`):",
            "",
            _table(["kwarg", "value"], [[f"`{k}`", _code(v)] for k, v in spec.kwargs.items()]),
            "## Action",
            "",
            f"`{env.action_space}`: the fraction of each wheel's nominal torque limit "
            "`(τR, τL)/τ_max`. Out-of-range entries are clipped; a non-finite one raises "
            "`ValueError` ([Reliability](../reliability.md)).",
            "",
            "## Observation",
            "",
            f'`observation="task"` (default), {len(obs_names)} float32 fields '
            "(`env.unwrapped.observation_names`):",
            "",
            _table(["index", "name"], [[i, f"`{n}`"] for i, n in enumerate(obs_names)]),
        ]
        m_env = gym.make(env_id, observation="measurement")
        try:
            m_names = list(m_env.unwrapped.observation_names)
            lines += [
                f'`observation="measurement"` (for controllers), `{m_env.observation_space}`:',
                "",
                ", ".join(f"`{n}`" for n in m_names),
                "",
            ]
        finally:
            m_env.close()
        if meas_names and meas_names != m_names:
            lines += [
                "`info['measurement_vector']` (in either mode): "
                + ", ".join(f"`{n}`" for n in meas_names),
                "",
            ]
        lines += [
            "## Kwargs",
            "",
            "Every env kwarg (the defaults of `NonholonomicEnv`; this id's own values are above). "
            "Any other kwarg goes to the reference's factory; an unknown one raises `TypeError` "
            "naming it.",
            "",
            _table(
                ["kwarg", "type", "default", "meaning"],
                [
                    [f"`{n}`", f"`{t}`" if t else "", f"`{d}`" if d else "", m]
                    for n, t, d, m in env_kwarg_rows()
                ],
            ),
            "## Reward",
            "",
        ]
        w = task.weights
        if dataclasses.is_dataclass(w):
            lines += [
                f"The shaped reward of the `{task.name}` task, with these weights "
                "(`RewardWeights`; the formula is in the tasks module, below):",
                "",
                _table(
                    ["weight", "value", "meaning"],
                    [
                        [
                            f"`{f.name}`",
                            getattr(w, f.name),
                            _field_comments(type(w)).get(f.name, ""),
                        ]
                        for f in dataclasses.fields(w)
                    ],
                ),
            ]
        tasks_mod = sys.modules[type(task).__module__]
        reward = _docstring_section(_docstring(tasks_mod), "Reward")
        if reward:
            lines += [_rst(reward), ""]
        lines += [
            "## Termination and truncation",
            "",
            f"* Truncated at `duration` = {u.config.duration:g} s ({u.config.max_steps} steps of "
            f"{u.config.dt:g} s).",
            f"* Terminated when the robot loses the reference: the task's distance is above "
            f"`max_error` = {task.max_error:g} m.",
        ]
        if getattr(u, "collision_terminates", False):
            lines.append("* Terminated on a collision (`info['collision']`).")
        lines += [
            "",
            "## Failure contract",
            "",
            _rst(_docstring_section(_docstring(env_cls), "**Episode**")),
            "",
            "See [Reliability](../reliability.md) for the whole contract.",
            "",
        ]
        return "\n".join(lines)
    finally:
        env.close()


def env_index() -> str:
    import gymnasium as gym

    rows = []
    for i in env_ids():
        k = gym.spec(i).kwargs
        rows.append(
            [
                f"[`{i}`](envs/{slug(i)}.md)",
                k.get("task", ""),
                k.get("plant", ""),
                k.get("robot", ""),
                k.get("reference", k.get("target", "")),
            ]
        )
    return _table(["id", "task", "plant", "robot", "reference / target"], rows)


def env_kwargs_table() -> str:
    return _table(
        ["kwarg", "type", "default", "meaning"],
        [
            [f"`{n}`", f"`{t}`" if t else "", f"`{d}`" if d else "", m]
            for n, t, d, m in env_kwarg_rows()
        ],
    )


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
                f"Gains ({{py:class}}`{gains.__module__}.{gains.__qualname__}`):",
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
        out += [f"### `{name}`", "", f"Made by: `{card.get('command', '')}`", ""]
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
    return {"envs": ids, "api": mods}


# -- docstrings that are not valid reStructuredText yet ---------------------------------------
#: one object name per line: docstrings shown verbatim (a literal block) because they are not
#: valid reStructuredText yet; any other invalid docstring fails the build
DEBT_FILE = Path(__file__).resolve().parents[1] / "docstring_debt.txt"
#: ``NH_DOCS_DEBT=write make docs`` rewrites DEBT_FILE from the build (after a module move)
DEBT_ENV = "NH_DOCS_DEBT"
_ROLE = re.compile(r":(?:\w+:)?\w+:`([^`]*)`")


def rst_problems(text: str, env: Any = None) -> list[str]:
    """The docutils warnings and errors of ``text`` parsed alone (Sphinx roles are replaced by
    literals first: they are checked by Sphinx itself; ``env``: the Sphinx build environment,
    which Sphinx's own directives need)."""
    import docutils.core

    text = _ROLE.sub(lambda m: "``" + m.group(1).replace("`", "") + "``", text)
    stream = io.StringIO()
    settings = {
        "report_level": 2,
        "halt_level": 5,
        "warning_stream": stream,
        "file_insertion_enabled": False,
        "raw_enabled": False,
    }
    if env is not None:
        settings["env"] = env
    try:
        doc = docutils.core.publish_doctree(text, settings_overrides=settings)
    except Exception as exc:  # a Sphinx directive that needs a real document: Sphinx checks it
        return [] if env is not None else [f"{type(exc).__name__}: {exc}"]
    del doc
    return re.findall(r"\((?:WARNING|ERROR|SEVERE)/\d\) (.*)", stream.getvalue())


class DocstringDebt:
    """``autodoc-process-docstring``: a docstring that is not valid reStructuredText is shown
    verbatim; it fails the build (a warning) unless its object is listed in :data:`DEBT_FILE`."""

    def __init__(self) -> None:
        self.listed = set()
        if DEBT_FILE.is_file():
            lines = DEBT_FILE.read_text(encoding="utf-8").splitlines()
            self.listed = {ln.strip() for ln in lines if ln.strip() and not ln.startswith("#")}
        self.invalid: set[str] = set()
        self.valid_listed: set[str] = set()
        self.write = os.environ.get(DEBT_ENV) == "write"

    def process(
        self, app: Any, what: str, name: str, obj: Any, options: Any, lines: list[str]
    ) -> None:
        from sphinx.util import logging

        owner = getattr(obj, "__module__", None)
        if what != "module" and isinstance(owner, str) and not name.startswith(owner + "."):
            return  # an imported member: autodoc skips it here, it is checked where it is defined
        problems = rst_problems("\n".join(lines), app.env) if lines else []
        if not problems:
            if name in self.listed:
                self.valid_listed.add(name)
            return
        self.invalid.add(name)
        if name not in self.listed and not self.write:
            logging.getLogger(__name__).warning(
                "docstring of %s is not valid reStructuredText (%s): fix it, or list it in "
                "docs/docstring_debt.txt",
                name,
                problems[0],
            )
        lines[:] = ["::", ""] + ["    " + ln for ln in lines] + [""]

    def finished(self, app: Any, exc: Exception | None) -> None:
        from sphinx.util import logging

        if exc is not None:
            return
        if self.write:
            DEBT_FILE.write_text(
                "# docstrings shown verbatim: not valid reStructuredText yet (docs/_ext/"
                "nh_docs_gen.py; NH_DOCS_DEBT=write make docs rewrites this list)\n"
                + "".join(f"{n}\n" for n in sorted(self.invalid)),
                encoding="utf-8",
            )
            return
        log = logging.getLogger(__name__)
        for name in sorted(self.valid_listed - self.invalid):
            log.warning(
                "docstring of %s is valid now: remove it from docs/docstring_debt.txt", name
            )


def setup(app: Any) -> dict[str, Any]:
    """The Sphinx extension: generate the pages before Sphinx reads the sources, and check the
    docstrings autodoc renders."""
    app.connect("builder-inited", lambda app: generate(app.srcdir))
    debt = DocstringDebt()
    app.connect("autodoc-process-docstring", debt.process, priority=600)  # after napoleon
    app.connect("build-finished", debt.finished)
    return {"parallel_read_safe": False, "parallel_write_safe": True}


if __name__ == "__main__":
    written = generate(sys.argv[1] if len(sys.argv) > 1 else Path(__file__).resolve().parents[1])
    print({k: len(v) for k, v in written.items()})
