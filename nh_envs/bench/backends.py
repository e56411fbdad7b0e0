"""Where the bench's episodes run: in local processes or as Ray tasks (``nh-envs bench --backend``).

A *backend* runs :class:`~nh_envs.evaluation.Job` objects and yields ``(index, EpisodeResult)``
as each one finishes (:meth:`imap`), in any order; :func:`execute` drives one over a list of jobs,
skips those a :class:`~nh_envs.bench.results_store.ResultsStore` already holds, writes each
finished episode to it at once and calls ``progress(n)``. Every job runs
``run_jobs([job], errors="record")`` (:mod:`nh_envs.evaluation.jobs`), so a policy's exception
is an episode with status ``"error"`` on every backend, and the numbers do not depend on the
backend (``step_cost_us`` aside, a wall-clock measurement).

* :class:`LocalBackend`: ``n_jobs`` spawned processes (serial for ``n_jobs = 1``), as
  ``nh-envs bench`` always ran.
* :class:`RayBackend`: one Ray task per job (``num_cpus=1``). With no address it starts a local
  Ray cluster of ``num_cpus`` CPUs; ``"auto"`` joins the cluster started on this machine by
  ``ray start``, ``"ray://host:10001"`` one through the Ray client, ``"host:6379"`` one by its
  GCS address; if Ray is already initialised in this process, that session is used. A task
  whose worker dies is retried (Ray's ``max_retries``, default 3); one that dies every time is
  an ``"error"`` episode naming the cause. The cluster's nodes import the same ``nh_envs`` (and
  the policies' packages) as the driver: install nh-envs on them.

This is the only module of ``nh_envs`` that imports Ray, and only inside :func:`import_ray`
(``pip install 'nh-envs[ray]'``); ``--backend ray`` without it raises an ``ImportError`` naming
that command.
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import logging
import multiprocessing
from collections.abc import Callable, Iterator, Sequence
from typing import Any, Protocol

from ..evaluation import EpisodeResult, Job, run_jobs
from ..validation import choice, integer

__all__ = [
    "BACKENDS",
    "RAY_HINT",
    "Backend",
    "LocalBackend",
    "RayBackend",
    "make_backend",
    "import_ray",
    "ray_session",
    "run_one",
    "execute",
]

BACKENDS = ("local", "ray")
RAY_HINT = "pip install 'nh-envs[ray]'"


class Backend(Protocol):
    """Runs jobs; yields ``(index into jobs, result)`` as each finishes."""

    name: str

    def imap(self, jobs: Sequence[Job]) -> Iterator[tuple[int, EpisodeResult]]: ...

    def close(self) -> None: ...


def run_one(job: Job) -> EpisodeResult:
    """One episode, a policy's exception recorded as status ``"error"`` (what a worker runs)."""
    return run_jobs([job], errors="record")[0]


def _error(job: Job, reason: str) -> EpisodeResult:
    return EpisodeResult(job.scenario, job.spec.name, job.seed, "error", reason=reason)


class LocalBackend:
    """``n_jobs`` spawned processes on this machine (serial, in this process, for one)."""

    name = "local"

    def __init__(self, n_jobs: int = 1) -> None:
        self.n_jobs = integer("n_jobs", n_jobs, lo=1)

    def imap(self, jobs: Sequence[Job]) -> Iterator[tuple[int, EpisodeResult]]:
        if self.n_jobs == 1 or len(jobs) <= 1:
            for i, job in enumerate(jobs):
                yield i, run_one(job)
            return
        ctx = multiprocessing.get_context("spawn")  # no fork of a process holding torch threads
        pool = cf.ProcessPoolExecutor(max_workers=min(self.n_jobs, len(jobs)), mp_context=ctx)
        try:
            futures = {pool.submit(run_one, job): i for i, job in enumerate(jobs)}
            for fut in cf.as_completed(futures):
                yield futures[fut], fut.result()
        finally:
            pool.shutdown(wait=True, cancel_futures=True)

    def close(self) -> None:
        pass

    def __enter__(self) -> LocalBackend:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()


def import_ray(what: str = "--backend ray") -> Any:
    """The ``ray`` module, or an ``ImportError`` saying that ``what`` needs it, and the install."""
    try:
        import ray
    except ImportError as exc:
        raise ImportError(f"{what} needs Ray; install it with: {RAY_HINT}") from exc
    return ray


@contextlib.contextmanager
def ray_session(
    address: str | None = None, num_cpus: int | None = None, what: str = "--backend ray"
) -> Iterator[Any]:
    """A Ray session: the process's own if Ray is initialised, else ``ray.init`` of ``address``
    (``None``: a new local cluster of ``num_cpus`` CPUs), shut down on exit. Yields ``ray``
    (``nh-envs sweep`` runs in one too)."""
    ray = import_ray(what)
    if ray.is_initialized():
        yield ray
        return
    kw: dict[str, Any] = {"logging_level": logging.WARNING}
    if address is None:
        kw.update(num_cpus=num_cpus, include_dashboard=False)
    ray.init(address=address, **kw)
    try:
        yield ray
    finally:
        ray.shutdown()


class RayBackend:
    """One Ray task per job (module docstring); use it as a context manager, or :meth:`close`."""

    name = "ray"

    def __init__(
        self, address: str | None = None, num_cpus: int | None = None, max_retries: int = 3
    ) -> None:
        if num_cpus is not None:
            num_cpus = integer("num_cpus", num_cpus, lo=1)
        self.max_retries = integer("max_retries", max_retries, lo=0)
        self._stack = contextlib.ExitStack()
        self._owns_session = not import_ray().is_initialized()
        self.ray = self._stack.enter_context(ray_session(address, num_cpus))
        self._task = self.ray.remote(num_cpus=1, max_retries=self.max_retries)(run_one)

    def imap(self, jobs: Sequence[Job]) -> Iterator[tuple[int, EpisodeResult]]:
        ray = self.ray
        index = {self._task.remote(job): i for i, job in enumerate(jobs)}
        pending = list(index)
        try:
            while pending:
                ready, pending = ray.wait(pending, num_returns=1, timeout=1.0)
                for ref in ready:
                    i = index[ref]
                    try:
                        res = ray.get(ref)
                    except ray.exceptions.RayError as exc:  # the worker died max_retries + 1 times
                        res = _error(jobs[i], f"Ray: {type(exc).__name__}: {exc}")
                    yield i, res
        finally:
            # Interrupted with tasks still queued or running. A session of our own ends in
            # close(), and Ray stops the tasks of a job whose driver has gone; a force-cancel
            # here races the reply of a task finishing at that moment, which Ray's core
            # worker answers by aborting the process (an exit code 1, not 130). In the
            # caller's session, ask them to stop (queued ones never start; running ones get a
            # KeyboardInterrupt).
            if pending and not self._owns_session:
                for ref in pending:
                    with contextlib.suppress(Exception):
                        ray.cancel(ref, force=False)

    def close(self) -> None:
        self._stack.close()

    def __enter__(self) -> RayBackend:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()


def make_backend(name: str, *, n_jobs: int = 1, address: str | None = None) -> Any:
    """``"local"`` (``n_jobs`` processes) or ``"ray"`` (a local cluster of ``n_jobs`` CPUs, or
    the cluster at ``address``); a context manager that closes it."""
    choice("backend", name, BACKENDS)
    if name == "local":
        if address is not None:
            raise ValueError("--address is for --backend ray")
        return LocalBackend(n_jobs)
    return RayBackend(address, num_cpus=None if address else n_jobs)


def _wants_series(job: Job, stored: EpisodeResult) -> bool:
    return job.keep_series and stored.applicable


def execute(
    jobs: Sequence[Job],
    backend: Backend,
    store: Any = None,
    progress: Callable[[int], Any] | None = None,
    rerun_series: bool = True,
) -> list[EpisodeResult]:
    """Run ``jobs`` on ``backend``; results in job order.

    With a ``store`` (:class:`~nh_envs.bench.results_store.ResultsStore`), the jobs it holds are
    not run again (``progress`` counts them at once), and each finished episode is written to it
    as it finishes. The store keeps metrics, not time series: with ``rerun_series`` a stored job
    that keeps its series (the first seed of each pair that ran, for the plots) runs again, and
    its line is not written twice.
    """
    out: list[EpisodeResult | None] = [
        store.get(job) if store is not None else None for job in jobs
    ]
    stored = [r is not None for r in out]
    todo = [
        i for i, r in enumerate(out) if r is None or (rerun_series and _wants_series(jobs[i], r))
    ]
    if store is not None:
        store.restored = len(jobs) - len(todo)
    if progress is not None and len(jobs) > len(todo):
        progress(len(jobs) - len(todo))
    for k, res in backend.imap([jobs[i] for i in todo]):
        i = todo[k]
        out[i] = res
        if store is not None and not stored[i]:
            store.add(jobs[i], res)
        if progress is not None:
            progress(1)
    return [r for r in out if r is not None]
