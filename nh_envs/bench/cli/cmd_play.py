"""``nh-envs play``: one rendered episode, in a pygame window or to a video file."""

from __future__ import annotations

import argparse
import math
import os
from collections.abc import Sequence
from typing import Any

from .arguments import add_policy_env, add_seed, add_trust_pickle
from .common import CLIError, check_env_id, parse_env_kwargs, progress_bar
from .table import fmt
from .video import VIDEO_EXTENSIONS, write_video

HELP = "render one episode (window or video)"
DESCRIPTION = "Run one episode with rendering: a pygame window, or a video file with --video."


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_policy_env(p)
    add_trust_pickle(p)
    add_seed(p, "seed")
    p.add_argument("--video", default=None, help="write out.gif or out.mp4 instead of a window")
    p.add_argument("--fps", type=float, default=25.0, help="video frame rate (default 25)")


def run(args: argparse.Namespace, argv: Sequence[str]) -> int:
    import gymnasium as gym

    from ...evaluation import Job, run_episode
    from ..policies import resolve_policy

    check_env_id(args.env)
    kw = parse_env_kwargs(args.env_kwargs)
    if "render_mode" in kw:
        raise CLIError("--env-kwargs must not set render_mode; play chooses it (--video or not)")
    if args.video:
        ext = os.path.splitext(args.video)[1].lower()
        if ext not in VIDEO_EXTENSIONS:
            raise CLIError(f"--video must end in .gif or .mp4, got {args.video!r}")
    spec = resolve_policy(args.policy, trust_pickle=args.trust_pickle)
    frames: list[Any] = []
    mode = "rgb_array" if args.video else "human"
    fps = float(args.fps)
    if not (math.isfinite(fps) and fps > 0):
        raise CLIError(f"--fps must be > 0, got {args.fps!r}")
    spec_kw = {**gym.spec(args.env).kwargs, **kw}
    steps = int(round(float(spec_kw.get("duration", 20.0)) / float(spec_kw.get("dt", 0.02))))
    bar = progress_bar(steps, f"play {spec.name}", "step")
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
        f"rmse_pos_ss={fmt(res.metrics['rmse_pos_ss'])} m"
        + (f" ({res.reason})" if res.reason else "")
    )
    if args.video:
        write_video(frames, args.video, fps)
        print(f"wrote {args.video} ({len(frames)} frames at {fps:g} fps)")
    return 0
