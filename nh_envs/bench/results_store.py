"""The bench's finished episodes as JSON lines, written as they finish: ``--resume`` reads them.

``nh-envs bench --out DIR`` appends one line per finished episode to ``DIR/episodes.jsonl``
(:data:`FILENAME`) and flushes and fsyncs it before the next one, so an interrupted run (Ctrl-C,
a killed driver or machine) leaves every episode that finished, and at most one partial last
line, which the reader skips (and :class:`ResultsStore` cuts off before it appends). A line::

    {"format": 1, "job": "<hash>", "scenario": "circle", "policy": "backstepping",
     "seed": 1000, "training_seed": null, "status": "ok", "steps": 1500, "reason": "",
     "metrics": {"rmse_pos": ...}}

``policy`` is the policy's name in the tables; ``training_seed`` the training seed of a
learned policy's run (``null`` for a policy without seeds: :mod:`nh_envs.bench.seeds`).

Floats are written by ``repr``, so they read back bit for bit; a non-finite metric is the string
``"nan"``, ``"inf"`` or ``"-inf"`` (the file stays standard JSON). ``job`` is a hash of what the
episode ran (scenario, policy and its settings, env id and kwargs, seed): a line of a changed
scenario or policy does not match the new job, which runs again. Episodes whose policy raised
(status ``"error"``) run again too, as do those of a policy object without a stable ``repr``.
Time series are not stored (several MB per episode); see :func:`nh_envs.bench.backends.execute`.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from typing import Any

from ..evaluation import EpisodeResult, Job

__all__ = ["FORMAT", "FILENAME", "ResultsStore", "job_key", "to_record", "from_record", "read"]

FORMAT = 1
FILENAME = "episodes.jsonl"
_FIELDS = ("job", "scenario", "policy", "seed", "status", "steps", "reason", "metrics")


def job_key(job: Job) -> str:
    """A hash of what ``job`` runs (its policy by ``repr``: a factory's name and settings)."""
    ident = [
        job.scenario,
        job.spec.name,
        int(job.seed),
        job.env_id,
        [list(kv) for kv in job.env_kwargs],
        repr(job.spec),
    ]
    text = json.dumps(ident, sort_keys=True, default=repr)
    return hashlib.sha256(text.encode()).hexdigest()[:20]


def _num(x: float) -> float | str:
    x = float(x)
    return x if math.isfinite(x) else repr(x)  # "nan", "inf", "-inf"


def to_record(job: Job, res: EpisodeResult) -> dict[str, Any]:
    """The JSON line of a finished episode (no time series)."""
    return {
        "format": FORMAT,
        "job": job_key(job),
        "scenario": res.scenario,
        "policy": getattr(job.spec, "policy_name", None) or res.policy,
        "seed": int(res.seed),
        "training_seed": getattr(job.spec, "training_seed", None),
        "status": res.status,
        "steps": int(res.steps),
        "reason": res.reason,
        "metrics": {k: _num(v) for k, v in res.metrics.items()},
    }


def from_record(rec: dict[str, Any]) -> EpisodeResult:
    """The :class:`EpisodeResult` of a line (``series`` None)."""
    mets = {k: float(v) for k, v in rec["metrics"].items()}
    return EpisodeResult(
        rec["scenario"],
        rec["policy"],
        int(rec["seed"]),
        rec["status"],
        mets,
        None,
        rec["reason"],
        int(rec["steps"]),
        rec.get("training_seed"),
    )


def _parse(line: bytes, where: str) -> dict[str, Any]:
    try:
        rec = json.loads(line)
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ValueError(
            f"{where}: not a JSON line ({exc}); the file is damaged: delete it, or rerun "
            "without --resume"
        ) from None
    if not isinstance(rec, dict) or rec.get("format") != FORMAT:
        raise ValueError(f"{where}: not a format-{FORMAT} episode line of nh-envs bench")
    missing = [f for f in _FIELDS if f not in rec]
    if missing:
        raise ValueError(f"{where}: the episode line has no {missing}")
    return rec


def _complete(path: str) -> tuple[bytes, int]:
    """The file's complete lines and their length in bytes (a partial last line left off)."""
    with open(path, "rb") as fh:
        data = fh.read()
    end = data.rfind(b"\n") + 1
    return data[:end], end


def read(path: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """Every complete line of an episodes file (a partial last line is skipped)."""
    p = os.fspath(path)
    body, _ = _complete(p)
    return [_parse(line, f"{p}:{n}") for n, line in enumerate(body.split(b"\n"), 1) if line.strip()]


class ResultsStore:
    """``episodes.jsonl``: the finished episodes of a bench run (module docstring).

    ``resume=False`` starts the file afresh; ``resume=True`` reads it (the last line of a job
    wins), cuts off a partial last line and appends. Use it as a context manager, or
    :meth:`close` it.
    """

    def __init__(self, path: str | os.PathLike[str], *, resume: bool = False) -> None:
        self.path = os.fspath(path)
        self._done: dict[str, dict[str, Any]] = {}
        self.restored = 0  # episodes this run took from the file (set by backends.execute)
        os.makedirs(os.path.dirname(os.path.abspath(self.path)), exist_ok=True)
        if resume and os.path.isfile(self.path):
            for rec in read(self.path):
                self._done[rec["job"]] = rec
            _, end = _complete(self.path)
            with open(self.path, "r+b") as fh:  # a partial last line would spoil the next one
                fh.truncate(end)
            self._fh = open(self.path, "a", encoding="utf-8")
        else:
            self._fh = open(self.path, "w", encoding="utf-8")

    def __len__(self) -> int:
        return len(self._done)

    def get(self, job: Job) -> EpisodeResult | None:
        """The stored episode of ``job`` (``None`` if absent or its policy raised)."""
        rec = self._done.get(job_key(job))
        if rec is None or rec["status"] == "error":
            return None
        return from_record(rec)

    def add(self, job: Job, res: EpisodeResult) -> None:
        """Append the episode's line and make it durable (flush + fsync) before returning."""
        rec = to_record(job, res)
        self._fh.write(json.dumps(rec, sort_keys=True) + "\n")
        self._fh.flush()
        os.fsync(self._fh.fileno())
        self._done[rec["job"]] = rec

    def close(self) -> None:
        if not self._fh.closed:
            self._fh.close()

    def __enter__(self) -> ResultsStore:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    @classmethod
    def in_dir(cls, out: str | os.PathLike[str], *, resume: bool = False) -> ResultsStore:
        """The store ``<out>/episodes.jsonl``."""
        return cls(os.path.join(os.fspath(out), FILENAME), resume=resume)
