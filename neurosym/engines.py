"""Where independent jobs run: in this process, in local worker processes, or on a Ray cluster.

Collection shards, benchmark tasks and their evaluation are each a pure function
``fn(shared, job)`` of the run's settings and one job.  An engine only maps such a
function over the jobs and hands every result back as it arrives; the caller writes
each one itself, atomically, in the folder layout it always had.  So an engine never
touches the output folder, workers need no shared file system, and a run interrupted
under one engine is resumed by another with the same result.

Ray is the scheduler for more than one machine: one Ray task per job, retried by Ray
(``max_retries``) when its worker process or node is lost; nothing here re-implements
scheduling.  Ray is imported only when a Ray engine is asked for (``neurosym[cluster]``).
"""

from __future__ import annotations

import logging
import os
import time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from contextlib import AbstractContextManager
from multiprocessing import active_children, get_context
from typing import Any, Protocol, TypeVar

from neurosym.errors import NeurosymError

S = TypeVar("S")
J = TypeVar("J")
R = TypeVar("R")

#: Times Ray runs a job again after its worker process (or node) died under it.
RAY_RETRIES = 3


class Engine(Protocol):
    """Maps ``fn(shared, job)`` over jobs; results come back as ``(job index, result)``."""

    #: For the record and the summary line, e.g. ``2 processes`` or ``ray local (2 CPUs)``.
    label: str
    #: Jobs running at once (processes, or the cluster's CPUs).
    workers: int
    #: Whether jobs run in processes that share the machine's cores (one torch thread each).
    parallel: bool
    #: Jobs run again because their worker was lost, over every ``map`` so far.
    retries: int

    def map(
        self,
        fn: Callable[[S, J], R],
        shared: S,
        jobs: Sequence[J],
        name: Callable[[J], str] = str,
    ) -> Iterator[tuple[int, R]]: ...


class ProgressBar(Protocol):
    """What a caller's ``progress(total, done)`` returns: tqdm's ``update`` and ``close``."""

    def update(self, n: int = 1) -> object: ...

    def close(self) -> object: ...


class Processes:
    """One process (``workers == 1``: here, in order) or a pool of spawned processes."""

    retries = 0

    def __init__(self, workers: int = 1) -> None:
        if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
            raise NeurosymError(f"workers must be an integer >= 1, got {workers!r}.")
        self.workers = workers
        self.parallel = workers > 1
        self.label = "1 process" if workers == 1 else f"{workers} processes"

    def map(
        self,
        fn: Callable[[S, J], R],
        shared: S,
        jobs: Sequence[J],
        name: Callable[[J], str] = str,
    ) -> Iterator[tuple[int, R]]:
        if self.workers == 1:
            for i, job in enumerate(jobs):
                yield i, fn(shared, job)
            return
        if not jobs:
            return
        before = set(active_children())
        with ProcessPoolExecutor(
            min(self.workers, len(jobs)),
            mp_context=get_context("spawn"),
            initializer=_install,
            initargs=(fn, shared),
        ) as pool:
            futures = {pool.submit(_run_installed, job): i for i, job in enumerate(jobs)}
            workers = set(active_children()) - before  # all started by the last submit
            try:
                for future in as_completed(futures):
                    yield futures[future], future.result()
            except BaseException:  # Ctrl-C, SIGTERM, a bad input or the caller stopping
                # What is done is the caller's already; the jobs still running are not
                # worth waiting for, and a worker left running outlives its parent.
                pool.shutdown(wait=False, cancel_futures=True)
                for worker in workers:
                    worker.terminate()
                raise

    def __enter__(self) -> Processes:
        return self

    def __exit__(self, *exc: object) -> None:
        return None


_INSTALLED: dict[str, Any] = {}


def _install(fn: Callable, shared: Any) -> None:
    """Pool initializer: the function and its shared settings travel once per process."""
    _INSTALLED["fn"], _INSTALLED["shared"] = fn, shared


def _run_installed(job: Any) -> Any:
    return _INSTALLED["fn"](_INSTALLED["shared"], job)


def _import_ray():
    try:
        import ray
    except ImportError:
        raise NeurosymError(
            "--ray needs Ray, which is not installed here; install neurosym[cluster] "
            "(pip install 'neurosym[cluster]') on this machine and on every node of the cluster."
        ) from None
    return ray


def _attempt(fn: Callable[[S, J], R], shared: S, job: J) -> tuple[int, R]:
    """Runs on a Ray worker: the result and which attempt produced it (0: the first)."""
    import ray

    # Ray keeps the attempt number of the running task only on its core worker; the
    # public runtime context does not expose it (checked by tests/test_engines.py).
    attempt = ray._private.worker.global_worker.core_worker.get_current_task_attempt_number()
    return attempt, fn(shared, job)


class RayCluster:
    """One Ray task per job on a cluster; ``local`` starts an in-process one on this machine.

    A Ray session that is already running in this process (``ray.init`` by the
    caller) is used as it is and left running; one started here is shut down at
    the end of the ``with`` block.  ``startup_seconds`` is the time joining or
    starting took.
    """

    parallel = True

    def __init__(self, address: str = "local", retries: int = RAY_RETRIES) -> None:
        self.ray = _import_ray()
        self.address = address
        self.max_retries = retries
        self.retries = 0
        self.workers = 0
        self.startup_seconds = 0.0
        self.label = f"ray {address}"
        self._owned = False

    def __enter__(self) -> RayCluster:
        ray = self.ray
        start = time.perf_counter()
        if not ray.is_initialized():
            # Worker output would tear the progress bar; Ray keeps it in its session logs,
            # and a job's exception comes back to the driver whole.
            common = {"log_to_driver": False, "logging_level": logging.WARNING}
            try:
                if self.address == "local":
                    ray.init(num_cpus=os.cpu_count(), include_dashboard=False, **common)
                else:
                    ray.init(address=self.address, **common)
            except ConnectionError as exc:
                raise NeurosymError(
                    f"--ray {self.address}: cannot join a Ray cluster there ({exc}); start one "
                    "with 'ray start --head' (docs/cluster.md) or use --ray local."
                ) from None
            self._owned = True
        self.startup_seconds = time.perf_counter() - start
        self.workers = max(1, int(ray.cluster_resources().get("CPU", 1)))
        self.label = f"ray {self.address} ({self.workers} CPUs)"
        return self

    def __exit__(self, *exc: object) -> None:
        if self._owned:
            self.ray.shutdown()
            self._owned = False

    def map(
        self,
        fn: Callable[[S, J], R],
        shared: S,
        jobs: Sequence[J],
        name: Callable[[J], str] = str,
    ) -> Iterator[tuple[int, R]]:
        ray = self.ray
        if not ray.is_initialized():
            raise RuntimeError("RayCluster.map outside its 'with' block")
        remote = ray.remote(num_cpus=1, max_retries=self.max_retries)(_attempt)
        shared_ref = ray.put(shared)  # once to the object store, not once per job
        pending = {remote.remote(fn, shared_ref, job): i for i, job in enumerate(jobs)}
        try:
            while pending:
                (ready,), _ = ray.wait(list(pending), num_returns=1)
                i = pending.pop(ready)
                attempt, result = self._get(ready, name(jobs[i]))
                self.retries += attempt
                yield i, result
        finally:
            for ref in pending:  # stopped early: the cluster stops working for us too
                ray.cancel(ref, force=True)

    def _get(self, ref: Any, what: str) -> Any:
        exceptions = self.ray.exceptions
        try:
            return self.ray.get(ref)
        except exceptions.RayTaskError as exc:
            if isinstance(exc.cause, NeurosymError):
                raise exc.cause from None  # bad input: the same paragraph as without Ray
            raise
        except (exceptions.WorkerCrashedError, exceptions.NodeDiedError) as exc:
            raise NeurosymError(
                f"{what}: the Ray worker running it was lost {self.max_retries + 1} times "
                f"({type(exc).__name__}); what finished is written, so running the same "
                "command again resumes."
            ) from None


def open_engine(workers: int, ray: str | None) -> AbstractContextManager[Engine]:
    """The engine a command's ``--workers N`` / ``--ray ADDRESS|local`` ask for."""
    if ray is None:
        return Processes(workers)
    if workers != 1:
        raise NeurosymError(
            f"--workers {workers} and --ray {ray} are alternatives: on Ray one job runs on "
            "every CPU of the cluster; leave out --workers."
        )
    if not ray.strip():
        raise NeurosymError("--ray needs a cluster address (HOST:PORT, or auto) or 'local'.")
    return RayCluster(ray)
