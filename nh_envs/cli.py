"""``nh-envs``: list, eval, bench, play and train (``nh-envs <command> --help``).

* ``nh-envs list``: env ids, baselines, shipped agents and suites.
* ``nh-envs eval --policy NAME|PATH --env ID [--env-kwargs JSON] [--episodes N] [--seed S]``:
  a metrics table (or ``--json``).
* ``nh-envs bench --suite default --policies all --out results/``: the leaderboard (CSV,
  Markdown, PNG plots, run.json).
* ``nh-envs play --policy ... --env ... [--video out.gif|out.mp4]``: render one episode.
* ``nh-envs train ...``: the agents package's trainer (needs ``pip install 'nh-envs[rl]'``).

Bad ids, kwargs, files or names print one clear ``error:`` line and exit with status 2
(``NH_ENVS_DEBUG=1`` shows the traceback instead).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shlex
import shutil
import subprocess
import sys
from collections.abc import Callable, Sequence
from typing import Any

from .metrics import METRICS as _METRICS

__all__ = ["main", "build_parser"]

_RL_HINT = "pip install 'nh-envs[rl]'"


class CLIError(Exception):
    """A user error: printed as one line, exit status 2."""


# -- helpers -----------------------------------------------------------------------------------
def _bar(total: int, desc: str, unit: str) -> Any:
    """A tqdm bar (or a silent stand-in without tqdm, or when total is 0)."""
    try:
        from tqdm.auto import tqdm
    except ImportError:  # tqdm ships with the [rl] extra
        tqdm = None
    if tqdm is None or total <= 0:

        class _Null:
            def update(self, n: int = 1) -> None:
                pass

            def close(self) -> None:
                pass

        return _Null()
    return tqdm(total=total, desc=desc, unit=unit, file=sys.stderr, dynamic_ncols=True)


def _env_kwargs(text: str | None) -> dict[str, Any]:
    if not text:
        return {}
    if os.path.isfile(text):
        with open(text, encoding="utf-8") as fh:
            text = fh.read()
    try:
        kw = json.loads(text)
    except json.JSONDecodeError as exc:
        raise CLIError(
            f"--env-kwargs is not valid JSON ({exc.msg} at char {exc.pos}): "
            f'{text!r}; example: \'{{"plant": "flexible", "epsilon": 1e-3}}\''
        ) from None
    if not isinstance(kw, dict):
        raise CLIError(f"--env-kwargs must be a JSON object, got {type(kw).__name__}: {text!r}")
    return kw


def _fmt(x: float) -> str:
    if isinstance(x, float) and not math.isfinite(x):
        return "nan"
    if x == 0:
        return "0"
    return f"{x:.3g}" if 1e-2 <= abs(x) < 1e4 else f"{x:.2e}"


def _table(headers: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    widths = [
        max(len(h), *(len(r[i]) for r in rows)) if rows else len(h) for i, h in enumerate(headers)
    ]
    line = "  ".join(h.ljust(w) for h, w in zip(headers, widths))
    sep = "  ".join("-" * w for w in widths)
    body = [
        "  ".join(c.rjust(w) if j else c.ljust(w) for j, (c, w) in enumerate(zip(r, widths)))
        for r in rows
    ]
    return "\n".join([line, sep, *body])


def _check_env_id(env_id: str) -> None:
    import gymnasium as gym

    import nh_envs  # noqa: F401

    if env_id not in gym.registry:
        known = sorted(k for k in gym.registry if k.startswith("nh_envs/"))
        raise CLIError(f"unknown env id {env_id!r}; choose one of {known} (see nh-envs list)")


def _resolve(name: str) -> Any:
    from .policies import resolve_policy

    return resolve_policy(name)


# -- list --------------------------------------------------------------------------------------
def cmd_list(args: argparse.Namespace) -> int:
    from .policies import agents_status, baseline_names, resolve_policy
    from .registration import ENV_IDS
    from .suites import SUITES

    ok, note = agents_status()
    agents: list[str] = []
    if ok:
        import agents as agents_pkg

        agents = sorted(agents_pkg.shipped())
    bl = []
    for n in baseline_names():
        spec = resolve_policy(n)
        bl.append(
            {"name": n, "tasks": list(spec.tasks or ()), "observation_mode": spec.observation_mode}
        )
    suites = {name: len(fn()) for name, fn in sorted(SUITES.items())}
    if args.json:
        print(
            json.dumps(
                {
                    "env_ids": sorted(ENV_IDS),
                    "baselines": bl,
                    "agents": agents,
                    "agents_note": note,
                    "suites": suites,
                },
                indent=2,
            )
        )
        return 0
    print("env ids:")
    for e in sorted(ENV_IDS):
        print(f"  {e}")
    print("baselines:")
    for b in bl:
        print(
            f"  {b['name']:24s} tasks={','.join(b['tasks'])}  observation={b['observation_mode']}"
        )
    print("agents:")
    if agents:
        for a in agents:
            print(f"  {a}")
    else:
        print(f"  (none{': ' + note if note else ''})")
    print("suites:")
    for suite, count in suites.items():
        print(f"  {suite:24s} {count} scenarios")
    return 0


# -- eval --------------------------------------------------------------------------------------
_EVAL_COLS = _METRICS  # every metric of benchmarks.md, in table order


def cmd_eval(args: argparse.Namespace) -> int:
    from .evaluation import evaluate

    _check_env_id(args.env)
    kw = _env_kwargs(args.env_kwargs)
    spec = _resolve(args.policy)
    bar = _bar(args.episodes, f"eval {spec.name}", "ep") if not args.json else None
    try:
        res = evaluate(
            spec,
            args.env,
            kw,
            episodes=args.episodes,
            seed=args.seed,
            n_jobs=args.n_jobs,
            keep_series=False,
            progress=bar.update if bar is not None else False,
        )
    finally:
        if bar is not None:
            bar.close()
    if args.json:
        print(
            json.dumps(
                {
                    "policy": res.policy,
                    "env_id": res.env_id,
                    "env_kwargs": kw,
                    "episodes": res.rows(),
                    "summary": {
                        k: dict(zip(("mean", "lo", "hi"), v)) for k, v in res.summary().items()
                    },
                },
                indent=2,
                default=float,
            )
        )
        return 0
    if not res.applicable:
        print(f"{res.policy} on {res.env_id}: not applicable ({res.episodes[0].reason})")
        return 0
    rows = []
    for e in res.episodes:
        rows.append(
            [str(e.seed), e.status, *(_fmt(e.metrics.get(k, math.nan)) for k in _EVAL_COLS)]
        )
    summ = res.summary()
    rows.append(["mean", "", *(_fmt(summ[k][0]) for k in _EVAL_COLS)])
    rows.append(["95% lo", "", *(_fmt(summ[k][1]) for k in _EVAL_COLS)])
    rows.append(["95% hi", "", *(_fmt(summ[k][2]) for k in _EVAL_COLS)])
    print(f"{res.policy} on {res.env_id} {json.dumps(kw) if kw else ''}".rstrip())
    print(_table(["seed", "status", *_EVAL_COLS], rows))
    for e in res.episodes:
        if e.reason:
            print(f"seed {e.seed}: {e.reason}")
    return 0


# -- bench -------------------------------------------------------------------------------------
def _policies(text: str) -> tuple[list[Any], list[str]]:
    from .policies import all_policies, baseline_names, resolve_policy

    notes: list[str] = []
    if text == "all":
        specs, note = all_policies(include_agents=True)
        if note:
            notes.append(note)
    elif text == "baselines":
        specs = [resolve_policy(n) for n in baseline_names()]
    elif text == "agents":
        from .policies import agent_names, agents_status

        ok, note = agents_status()
        if not ok:
            raise CLIError(f"--policies agents: {note}")
        specs = [resolve_policy(n) for n in agent_names()]
    else:
        names = [t.strip() for t in text.split(",") if t.strip()]
        if not names:
            raise CLIError("--policies is empty; give 'all', 'baselines', 'agents' or names")
        specs = [resolve_policy(n) for n in names]
    if not specs:
        raise CLIError(f"--policies {text!r} selects no policy (see nh-envs list)")
    return specs, notes


def cmd_bench(args: argparse.Namespace, argv: Sequence[str]) -> int:
    from .leaderboard import run_bench, write_results
    from .suites import get_suite, validate_suite

    scenarios = get_suite(args.suite)
    if args.scenarios:
        want = [s.strip() for s in args.scenarios.split(",") if s.strip()]
        names = {s.name for s in scenarios}
        unknown = [w for w in want if w not in names]
        if unknown:
            raise CLIError(
                f"--scenarios: unknown scenario(s) {unknown} in suite "
                f"{args.suite!r}; choose from {sorted(names)}"
            )
        scenarios = [s for s in scenarios if s.name in want]
    specs, notes = _policies(args.policies)
    validate_suite(scenarios, check_envs=True)  # a bad kwarg fails now, naming the scenario
    for n in notes:
        print(f"note: {n}", file=sys.stderr)
    n_jobs = args.n_jobs
    n_eps = sum(len(sc.seeds) for sc in scenarios) * len(specs)
    print(
        f"bench: suite {args.suite!r}: {len(scenarios)} scenarios x {len(specs)} policies "
        f"({', '.join(s.name for s in specs)}), {n_eps} episodes on {n_jobs} process(es)",
        file=sys.stderr,
    )
    bar = _bar(n_eps, "episodes", "ep")
    try:
        res = run_bench(
            args.suite, scenarios, specs, n_jobs=n_jobs, progress=bar.update, notes=notes
        )
    finally:
        bar.close()
    plotted = {e.scenario for e in res.episodes if e.series is not None and e.applicable}
    pbar = _bar(len(plotted) if not args.no_plots else 0, "plots", "scenario")
    try:
        paths = write_results(
            res,
            args.out,
            command=shlex.join(["nh-envs", *argv]),
            argv=list(sys.argv),
            n_jobs=n_jobs,
            plots=not args.no_plots,
            progress=pbar.update,
        )
    finally:
        pbar.close()
    print(
        f"wrote {paths['csv']}, {paths['md']}, {paths['run']} and {len(paths['plots'])} "
        f"plots in {res.wall_time_s:.0f} s of evaluation",
        file=sys.stderr,
    )
    if res.errors:
        print(
            f"error: {len(res.errors)} episode(s) raised; first: {res.errors[0].scenario} / "
            f"{res.errors[0].policy}: {res.errors[0].reason} (all in {paths['run']})",
            file=sys.stderr,
        )
        return 1
    return 0


# -- play --------------------------------------------------------------------------------------
def _write_video(frames: list[Any], path: str, fps: float) -> None:
    import numpy as np

    if not frames:
        raise CLIError("no frames were rendered")
    ext = os.path.splitext(path)[1].lower()
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    if ext == ".gif":
        try:
            from PIL import Image
        except ImportError as exc:
            raise CLIError("writing a .gif needs Pillow: pip install 'nh-envs[plots]'") from exc
        imgs = [Image.fromarray(np.asarray(f, dtype=np.uint8)) for f in frames]
        imgs[0].save(
            path,
            save_all=True,
            append_images=imgs[1:],
            duration=max(1, int(round(1000.0 / fps))),
            loop=0,
        )
        return
    if ext == ".mp4":
        ffmpeg = shutil.which("ffmpeg")
        if ffmpeg is None:
            raise CLIError(
                "writing an .mp4 needs the ffmpeg program on PATH; install ffmpeg or "
                "write a .gif instead (--video out.gif)"
            )
        h, w = np.asarray(frames[0]).shape[:2]
        cmd = [
            ffmpeg,
            "-y",
            "-loglevel",
            "error",
            "-f",
            "rawvideo",
            "-pix_fmt",
            "rgb24",
            "-s",
            f"{w}x{h}",
            "-r",
            f"{fps:g}",
            "-i",
            "-",
            "-pix_fmt",
            "yuv420p",
            "-vf",
            "pad=ceil(iw/2)*2:ceil(ih/2)*2",
            path,
        ]
        proc = subprocess.Popen(cmd, stdin=subprocess.PIPE)
        assert proc.stdin is not None
        for f in frames:
            proc.stdin.write(np.ascontiguousarray(f, dtype=np.uint8).tobytes())
        proc.stdin.close()
        if proc.wait() != 0:
            raise CLIError(f"ffmpeg failed writing {path!r}")
        return
    raise CLIError(f"--video must end in .gif or .mp4, got {path!r}")


def cmd_play(args: argparse.Namespace) -> int:
    from .evaluation import Job, run_episode

    _check_env_id(args.env)
    kw = _env_kwargs(args.env_kwargs)
    if "render_mode" in kw:
        raise CLIError("--env-kwargs must not set render_mode; play chooses it (--video or not)")
    if args.video:
        ext = os.path.splitext(args.video)[1].lower()
        if ext not in (".gif", ".mp4"):
            raise CLIError(f"--video must end in .gif or .mp4, got {args.video!r}")
    spec = _resolve(args.policy)
    frames: list[Any] = []
    mode = "rgb_array" if args.video else "human"
    fps = float(args.fps)
    if not (math.isfinite(fps) and fps > 0):
        raise CLIError(f"--fps must be > 0, got {args.fps!r}")
    import gymnasium as gym

    spec_kw = {**gym.spec(args.env).kwargs, **kw}
    steps = int(round(float(spec_kw.get("duration", 20.0)) / float(spec_kw.get("dt", 0.02))))
    bar = _bar(steps, f"play {spec.name}", "step")
    state = {"k": 0, "stride": 1}

    def on_step(env: Any) -> None:
        if state["k"] > 0:
            bar.update(1)
        if args.video:
            if state["k"] == 0:
                src = float(env.metadata.get("render_fps", 50))
                state["stride"] = max(1, int(round(src / fps)))
            if state["k"] % state["stride"] == 0:
                frames.append(env.render())
        state["k"] += 1

    job = Job(args.env, spec, args.env, tuple(sorted(kw.items())), int(args.seed), False)
    try:
        res = run_episode(job, render_mode=mode, on_step=on_step)
    except (ImportError, RuntimeError) as exc:
        raise CLIError(str(exc)) from exc
    finally:
        bar.close()
    if res.status == "not_applicable":
        raise CLIError(f"{spec.name} cannot run {args.env}: {res.reason}")
    print(
        f"{spec.name} on {args.env}: {res.status}, {res.steps} steps, "
        f"rmse_pos_ss={_fmt(res.metrics['rmse_pos_ss'])} m"
        + (f" ({res.reason})" if res.reason else "")
    )
    if args.video:
        _write_video(frames, args.video, fps)
        print(f"wrote {args.video} ({len(frames)} frames at {fps:g} fps)")
    return 0


# -- train -------------------------------------------------------------------------------------
def cmd_train(rest: Sequence[str]) -> int:
    try:
        import stable_baselines3  # noqa: F401
        import torch  # noqa: F401
    except ImportError as exc:
        raise CLIError(
            f"nh-envs train needs torch and stable-baselines3 ({exc.name} is missing): {_RL_HINT}"
        ) from None
    try:
        from agents.cli import main_train
    except ImportError as exc:
        raise CLIError(
            f"nh-envs train: the agents package is not available ({exc}); {_RL_HINT}"
        ) from None
    return int(main_train(list(rest)) or 0)


# -- parser ------------------------------------------------------------------------------------
def _positive_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {text!r}") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {v}")
    return v


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="nh-envs",
        description="nh-envs: nonholonomic robot environments, baselines and benchmarks.",
    )
    sub = p.add_subparsers(dest="command", metavar="{list,eval,bench,play,train}")
    sub.required = True

    pl = sub.add_parser(
        "list",
        help="env ids, baselines, agents and suites",
        description="List the env ids, baselines, shipped agents and suites.",
    )
    pl.add_argument("--json", action="store_true", help="print JSON")

    pe = sub.add_parser(
        "eval",
        help="evaluate one policy on one env",
        description="Evaluate a policy on an env and print its metrics.",
    )
    pe.add_argument("--policy", required=True, help="baseline or shipped agent name, or a path")
    pe.add_argument("--env", required=True, help="env id, e.g. nh_envs/Tracking-v0")
    pe.add_argument(
        "--env-kwargs", default=None, help="JSON object (or a .json file) of env kwargs"
    )
    pe.add_argument("--episodes", type=_positive_int, default=5, help="episodes (default 5)")
    pe.add_argument("--seed", type=int, default=1000, help="first seed (default 1000)")
    pe.add_argument("--n-jobs", type=_positive_int, default=1, help="processes (default 1)")
    pe.add_argument("--json", action="store_true", help="print JSON instead of a table")

    pb = sub.add_parser(
        "bench",
        help="run a suite and write the leaderboard",
        description="Evaluate policies on a scenario suite and write "
        "leaderboard.csv, leaderboard.md, run.json and PNG plots.",
    )
    pb.add_argument("--suite", default="default", help="suite name or .yaml/.json file")
    pb.add_argument(
        "--policies",
        default="all",
        help="'all' (baselines + shipped agents), 'baselines', 'agents' or a "
        "comma-separated list of names/paths",
    )
    pb.add_argument("--out", default="results", help="output folder (default results/)")
    pb.add_argument(
        "--n-jobs",
        type=_positive_int,
        default=max(1, os.cpu_count() or 1),
        help="processes (default: every core)",
    )
    pb.add_argument("--scenarios", default=None, help="comma-separated subset of the suite")
    pb.add_argument("--no-plots", action="store_true", help="skip the PNG plots")

    pp = sub.add_parser(
        "play",
        help="render one episode (window or video)",
        description="Run one episode with rendering: a pygame window, or a "
        "video file with --video.",
    )
    pp.add_argument("--policy", required=True, help="baseline or shipped agent name, or a path")
    pp.add_argument("--env", required=True, help="env id")
    pp.add_argument("--env-kwargs", default=None, help="JSON object of env kwargs")
    pp.add_argument("--seed", type=int, default=1000, help="seed (default 1000)")
    pp.add_argument("--video", default=None, help="write out.gif or out.mp4 instead of a window")
    pp.add_argument("--fps", type=float, default=25.0, help="video frame rate (default 25)")

    sub.add_parser(
        "train",
        help="train an agent (agents package; needs nh-envs[rl])",
        add_help=False,
        description="Delegates to agents.cli.main_train; run nh-envs train --help.",
    )
    return p


def _run(argv: list[str]) -> int:
    if argv and argv[0] == "train":
        return cmd_train(argv[1:])
    parser = build_parser()
    args = parser.parse_args(argv)
    handlers: dict[str, Callable[[], int]] = {
        "list": lambda: cmd_list(args),
        "eval": lambda: cmd_eval(args),
        "bench": lambda: cmd_bench(args, argv),
        "play": lambda: cmd_play(args),
    }
    return handlers[args.command]()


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


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
