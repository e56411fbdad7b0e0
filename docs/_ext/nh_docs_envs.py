"""The generated page of every registered env id, and THE function that reads the env kwargs
(:func:`env_kwarg_rows`: the one place to adapt when the core's kwarg list changes shape)."""

from __future__ import annotations

import dataclasses
import inspect
import re
import sys

from nh_docs_common import _code, _docstring, _md, _rst, _table, env_ids, slug

# -- the env kwargs: the one place the integrator adapts ------------------------------------
#: meanings of the kwargs that have no EnvConfig field comment; used only while the core has
#: no kwarg list with meanings (the core refactor gives ENV_KWARGS name/type/default/meaning,
#: and then this table is not read)


def _field_comments(cls: type) -> dict[str, str]:
    """``name -> comment`` of the fields of a dataclass and of its dataclass bases."""
    out: dict[str, str] = {}
    for klass in cls.__mro__:
        if dataclasses.is_dataclass(klass):
            for k, v in _own_field_comments(klass).items():
                out.setdefault(k, v)
    return out


def _own_field_comments(cls: type) -> dict[str, str]:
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
    """Every env kwarg as ``(name, type, default, meaning)``, from the one list of the env's
    kwargs, :data:`nh_envs.sim.kwargs.ENV_KWARG_SPECS` (the env takes its kwargs from it)."""
    from nh_envs.sim.kwargs import ENV_KWARG_SPECS

    return [(k.name, k.type, repr(k.default), k.doc) for k in ENV_KWARG_SPECS]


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
                f"{k['duration']:g} s" if "duration" in k else "",
            ]
        )
    return _table(["id", "task", "plant", "robot", "reference / target", "duration"], rows)


def env_kwargs_table() -> str:
    return _table(
        ["kwarg", "type", "default", "meaning"],
        [
            [f"`{n}`", f"`{t}`" if t else "", f"`{d}`" if d else "", m]
            for n, t, d, m in env_kwarg_rows()
        ],
    )
