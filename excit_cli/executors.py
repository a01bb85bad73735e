"""Where a benchmark's or a study's independent runs go: here, forked workers, or Dask.

A benchmark or a study is a list of independent tasks, one run each (a benchmark's
(scenario, method, seed)); an executor calls ``fn(*task)`` for every task and returns the
results in task order, whatever order they finished in, so the results and the files made of
them do not depend on where the runs went or on how many workers there were (every run is
seeded). ``on_done(index, result)`` is told of each as it finishes (progress).

- :class:`LocalExecutor`: ``processes`` runs at a time in forked workers (Linux; elsewhere, or
  with 1, in this process). A fork starts with whatever this process has built (the cache of
  the task function's module), so only the task and its result are pickled. A worker that
  dies breaks the pool: the runs in flight go again, one at a time, and only a run that kills
  its worker alone is counted (``retries`` such deaths at most).
- :class:`DaskExecutor`: every task is one Dask task on a running dask.distributed scheduler
  (``--scheduler ADDRESS``). dask is imported only here, only when it is asked for (the
  ``cluster`` extra). A worker that dies loses only the task it ran: the scheduler gives that
  task to another worker; a task that raises is retried ``retries`` times. The workers need
  this very excit installed, as the task functions travel by name: its version and a digest of
  its source are compared with every worker's on connecting (:class:`WorkerBuildError`).
"""

from __future__ import annotations

import functools
import hashlib
import multiprocessing
import signal
import socket
import sys
import time
from collections import deque
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path
from types import TracebackType
from typing import Any, Protocol, TypeVar

from excit_cli.errors import ExcitError, MissingPackageError, WorkerError

R = TypeVar("R")
Task = tuple[Any, ...]
OnDone = Callable[[int, Any], None]

# How long a scheduler may take to answer before it counts as unreachable [s].
CONNECT_TIMEOUT_S = 5.0
# How often a task that raised is tried again on a cluster (a worker's death is not counted:
# the scheduler reschedules that task itself, up to distributed's allowed-failures); in the
# forked pool, how often a run may kill its worker while alone before it is given up.
RETRIES = 2


class SchedulerError(ExcitError):
    """The Dask scheduler cannot be reached, or has no worker (exit code 2: the address is
    the user's)."""

    def __init__(self, address: str, reason: str, answered: bool = False) -> None:
        if answered:
            problem = f"the scheduler has no worker after {CONNECT_TIMEOUT_S:g} s"
            fix = "start some (`dask worker ADDRESS --nthreads 1`)"
        else:
            problem = f"no Dask scheduler answered ({reason})"
            fix = "start one (`dask scheduler`, then `dask worker ADDRESS`)"
        super().__init__(
            f"--scheduler {address}: {problem}; {fix} or leave --scheduler out to run on this "
            "machine"
        )
        self.address = address


class Executor(Protocol):
    """Runs independent tasks and returns their results in task order."""

    @property
    def workers(self) -> int:
        """Runs at a time (for the report)."""
        ...

    def describe(self) -> str:
        """Where the runs go, in words."""
        ...

    def __enter__(self) -> Executor: ...

    def __exit__(
        self,
        kind: type[BaseException] | None,
        error: BaseException | None,
        trace: TracebackType | None,
    ) -> None: ...

    def run(
        self, fn: Callable[..., R], tasks: Sequence[Task], on_done: OnDone | None = None
    ) -> list[R]:
        """``fn(*task)`` for every task, in task order; ``on_done`` as each one finishes."""
        ...


def _init_worker() -> None:
    """A forked worker ignores Ctrl-C (this process ends it) and dies on SIGTERM."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


class LocalExecutor:
    """``processes`` runs at a time on this machine, in forked workers (1: in this process).

    At most ``processes`` runs are handed to the pool at a time, so a run in flight is one a
    worker holds. A worker process that dies (killed, out of memory) breaks the whole pool
    (concurrent.futures ends the others): the runs that were in flight go again, one at a time
    in a pool of their own, then the rest at full width (seeded, so with the same results). A
    run that kills its worker while alone more than ``retries`` times is given up
    (:class:`WorkerError`); deaths spread over a long benchmark never add up. A run that
    raises is not retried: it would raise again.
    """

    def __init__(self, processes: int = 1, retries: int = RETRIES) -> None:
        self.processes = processes
        self.retries = retries

    @property
    def workers(self) -> int:
        return self.processes

    def describe(self) -> str:
        return f"{self.processes} process{'es' if self.processes > 1 else ''} on this machine"

    def __enter__(self) -> LocalExecutor:
        return self

    def __exit__(self, *exc: object) -> None:
        return None

    def run(
        self, fn: Callable[..., R], tasks: Sequence[Task], on_done: OnDone | None = None
    ) -> list[R]:
        from excit_cli.excitation.parallel import can_fork

        results: dict[int, R] = {}
        if self.processes == 1 or len(tasks) <= 1 or not can_fork():
            for k, task in enumerate(tasks):
                results[k] = fn(*task)
                if on_done is not None:
                    on_done(k, results[k])
            return [results[k] for k in range(len(tasks))]
        context = multiprocessing.get_context("fork")
        fresh, suspects = deque(range(len(tasks))), deque[int]()
        deaths = [0] * len(tasks)
        while fresh or suspects:
            # After a death the runs that were in flight go one at a time: a run that kills
            # its worker alone is the one to blame, and only it is counted.
            alone = bool(suspects)
            queue = suspects if alone else fresh
            width = 1 if alone else min(self.processes, len(fresh))
            lost = _pool_run(fn, tasks, queue, width, context, on_done, results)
            if alone and lost:
                (k,) = lost
                deaths[k] += 1
                if deaths[k] > self.retries:
                    raise WorkerError(
                        f"run {k + 1} of {len(tasks)} killed the worker process running it "
                        f"alone {deaths[k]} times (killed, or out of memory?) and was given up"
                    )
                suspects.appendleft(k)
            else:
                suspects.extend(sorted(lost))
        return [results[k] for k in range(len(tasks))]


def _pool_run(
    fn: Callable[..., R],
    tasks: Sequence[Task],
    queue: deque[int],
    width: int,
    context: Any,
    on_done: OnDone | None,
    results: dict[int, R],
) -> list[int]:
    """Run ``queue``'s tasks in one forked pool, ``width`` in flight at most (so a run in
    flight is a run a worker holds), until the queue is empty or a worker dies: then the
    runs in flight are returned (a dead worker breaks the whole pool), the rest stay queued."""
    pool = ProcessPoolExecutor(width, context, _init_worker)
    in_flight: dict[Future[R], int] = {}
    lost: list[int] = []
    try:
        while queue or in_flight:
            while queue and len(in_flight) < width and not lost:
                k = queue.popleft()
                try:
                    in_flight[pool.submit(fn, *tasks[k])] = k
                except BrokenProcessPool:
                    lost.append(k)
            if not in_flight:
                break
            done, _ = wait(in_flight, return_when=FIRST_COMPLETED)
            for future in done:
                k = in_flight.pop(future)
                try:
                    results[k] = future.result()
                except BrokenProcessPool:
                    lost.append(k)
                    continue
                if on_done is not None:
                    on_done(k, results[k])
            if lost and not in_flight:
                break
    except BaseException:
        _end(pool)  # interrupted or failed: the runs still going are ended
        raise
    pool.shutdown()
    return lost


def _end(pool: ProcessPoolExecutor) -> None:
    """End a pool's workers now, without waiting for their runs."""
    workers = list(getattr(pool, "_processes", {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for worker in workers:
        worker.terminate()


class DaskExecutor:
    """Every task one Dask task on the scheduler at ``address`` (connected on ``with``)."""

    def __init__(self, address: str, retries: int = RETRIES) -> None:
        self.address = address
        self.retries = retries
        self._client: Any = None

    @property
    def workers(self) -> int:
        if self._client is None:
            return 0
        return int(sum(self._client.nthreads().values()))

    def describe(self) -> str:
        return f"the Dask scheduler at {self.address} ({self.workers} worker threads)"

    def __enter__(self) -> DaskExecutor:
        try:
            from distributed import Client
            from distributed.comm.addressing import get_address_host_port
        except ImportError as exc:
            raise MissingPackageError(
                "distributed",
                "--scheduler needs dask.distributed: pip install 'excit[cluster]'",
            ) from exc
        try:
            # An address that is no address, or a port nobody listens on, is told at once
            # (a Client would retry for its whole timeout, and a half-made one complains at
            # exit); then the Client, bounded by the same timeout.
            host, port = get_address_host_port(self.address)
            socket.create_connection((host, port), timeout=CONNECT_TIMEOUT_S).close()
            self._client = Client(self.address, timeout=CONNECT_TIMEOUT_S, set_as_default=False)
        except (OSError, TimeoutError, ValueError) as exc:
            raise SchedulerError(self.address, _first_line(exc)) from None
        try:  # a scheduler without workers would hold the runs forever
            self._client.wait_for_workers(1, timeout=CONNECT_TIMEOUT_S)
            check_workers_build(self._client, self.address, excit_build())
        except (OSError, TimeoutError) as exc:
            self.__exit__()
            raise SchedulerError(self.address, "", answered=True) from exc
        except (WorkerBuildError, SchedulerError):
            self.__exit__()
            raise
        return self

    def __exit__(self, *exc: object) -> None:
        if self._client is not None:
            self._client.close()
            self._client = None

    def run(
        self, fn: Callable[..., R], tasks: Sequence[Task], on_done: OnDone | None = None
    ) -> list[R]:
        from distributed import as_completed as finished

        assert self._client is not None, "DaskExecutor.run outside its with block"
        if not tasks:
            return []
        futures = self._client.map(fn, *zip(*tasks, strict=True), pure=False, retries=self.retries)
        index = {future.key: k for k, future in enumerate(futures)}
        results: dict[int, R] = {}
        try:
            for future in finished(futures, loop=self._client.loop):
                k = index[future.key]
                results[k] = _result(future)
                if on_done is not None:
                    on_done(k, results[k])
        except BaseException:
            self._client.cancel(futures)
            raise
        return [results[k] for k in range(len(tasks))]


class WorkerBuildError(ExcitError):
    """The scheduler's workers run another excit than this one, or none (exit code 2: the
    cluster is the user's to set up). Tasks travel by name, so another build would run other
    code, or fail to find it, in the middle of a benchmark."""

    def __init__(self, address: str, worker: str, theirs: str, ours: str) -> None:
        super().__init__(
            f"--scheduler {address}: worker {worker} runs {theirs}, this is {ours}; install "
            "this excit on every worker (pip install 'excit[cluster]' from the same source)"
        )
        self.address = address
        self.worker = worker


# The packages whose versions decide a run's numbers besides excit's own code and data.
NUMERIC_PACKAGES = ("numpy", "scipy", "pin", "cma", "example-robot-data")


@functools.cache
def excit_build() -> str:
    """This excit, in words a worker's can be compared with: its version, a digest of its
    source and shipped data (sha256 of the path and bytes of every module, robot and config;
    a version stays 0.1.0 across commits) and the numeric packages' versions.

    Computed once per process, at its first call (in a worker: as the check unpickles it,
    before any task), so a later reinstall on disk does not hide the code it has loaded.
    """
    from importlib.metadata import PackageNotFoundError, version

    from excit_cli.files.resources import data_dir
    from excit_cli.version import __version__

    root = Path(__file__).parent
    digest = hashlib.sha256()
    for base, pattern in ((root, "*.py"), (data_dir("robots"), "*"), (data_dir("configs"), "*")):
        for path in sorted(p for p in base.rglob(pattern) if p.is_file()):
            name = f"{base.name}/{path.relative_to(base).as_posix()}"
            if "__pycache__" not in name:
                digest.update(name.encode() + b"\0" + path.read_bytes())
    versions = []
    for package in NUMERIC_PACKAGES:
        try:
            versions.append(f"{package} {version(package)}")
        except PackageNotFoundError:
            versions.append(f"no {package}")
    return f"excit {__version__} (source {digest.hexdigest()[:12]}; {', '.join(versions)})"


def check_workers_build(client: Any, address: str, ours: str) -> None:
    """Every worker of ``client`` runs the excit described by ``ours``.

    Workers that join after this check are not checked (a cluster is best started whole
    before ``--scheduler`` connects).

    Raises:
        WorkerBuildError: one runs another, an older excit without this check, or none.
        SchedulerError: the scheduler stops answering meanwhile.
    """
    try:
        theirs: dict[str, str] = client.run(excit_build)
    except (OSError, TimeoutError) as exc:
        raise SchedulerError(address, _first_line(exc)) from None
    except AttributeError:  # unpickled by name on a worker whose excit has no excit_build
        raise WorkerBuildError(address, "(one of them)", "an older excit", ours) from None
    except Exception as exc:  # raised on a worker: e.g. no excit_cli to import there
        raise WorkerBuildError(
            address, "(one of them)", f"no usable excit ({_first_line(exc)})", ours
        ) from None
    for worker, build in sorted(theirs.items()):
        if build != ours:
            raise WorkerBuildError(address, worker, build, ours)


def _result(future: Any) -> Any:
    """A finished task's result; a task that killed every worker it ran on is a WorkerError."""
    from distributed import KilledWorker

    try:
        return future.result()
    except KilledWorker as exc:
        raise WorkerError(
            f"a run killed the workers it ran on and was given up: {_first_line(exc)}"
        ) from None


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip() or type(exc).__name__
    return text.splitlines()[0]


def executor_for(processes: int = 1, scheduler: str | None = None) -> Executor:
    """The executor of a request: the scheduler's if one is named, else ``processes`` here."""
    if scheduler is not None:
        return DaskExecutor(scheduler)
    return LocalExecutor(processes)


class InOrder:
    """An ``on_done`` that hands results on in task order: each as soon as all before it are in.

    A study's runs.jsonl written through it has the same lines in the same order whatever
    the executor (and a study cut short has a prefix of them).
    """

    def __init__(self, take: Callable[[int, Any], None]) -> None:
        self._take = take
        self._waiting: dict[int, Any] = {}
        self._next = 0

    def __call__(self, index: int, result: Any) -> None:
        self._waiting[index] = result
        while self._next in self._waiting:
            self._take(self._next, self._waiting.pop(self._next))
            self._next += 1


def run_in_order(
    fn: Callable[..., R],
    tasks: Sequence[Task],
    take: Callable[[int, R], None],
    executor: Executor,
    tell: Callable[[str], None] | None = None,
) -> list[R]:
    """A study's tasks on an executor (entered): ``take`` each result in task order as soon
    as it can be, ``tell`` a progress line with the ETA as each run finishes."""
    progress = Progress(len(tasks))
    ordered = InOrder(take)

    def done(index: int, result: R) -> None:
        line = progress.tick()
        if tell is not None:
            tell(f"run {index + 1} done ({line})")
        ordered(index, result)

    return executor.run(fn, tasks, done)


def to_stderr(line: str) -> None:
    """A study's ``tell``: the progress line on stderr, at once."""
    print(line, file=sys.stderr, flush=True)


class Progress:
    """Runs done of ``total`` and the time the rest will take at the pace so far.

    Args:
        total: runs in all.
        clock: seconds [s] (monotonic); replaceable in tests.
    """

    def __init__(self, total: int, clock: Callable[[], float] = time.monotonic) -> None:
        self.total = total
        self.done = 0
        self._clock = clock
        self._start = clock()

    def tick(self) -> str:
        """Count one run done; '3/16, ETA 1 min 05 s' (or '16/16, 85 s' at the end)."""
        self.done += 1
        elapsed = self._clock() - self._start
        if self.done >= self.total:
            return f"{self.done}/{self.total}, {elapsed:.0f} s"
        left = elapsed / self.done * (self.total - self.done)
        return f"{self.done}/{self.total}, ETA {_duration(left)}"


def _duration(seconds: float) -> str:
    minutes, secs = divmod(round(seconds), 60)
    hours, minutes = divmod(minutes, 60)
    if hours:
        return f"{hours} h {minutes:02d} min"
    return f"{minutes} min {secs:02d} s" if minutes else f"{secs} s"
