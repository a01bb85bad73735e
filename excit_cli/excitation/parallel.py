"""Evaluating a batch of candidates on several processes: this one and forked workers.

A worker is a fork of this process, so it starts with the problem already built (nothing is
pickled but the candidates and their results), and it runs the very same code on the same
numbers: a candidate's result does not depend on which process computed it. Where fork is
not available (not Linux), the batch is evaluated here, one candidate at a time.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import signal
import sys
from collections.abc import Callable
from multiprocessing.connection import Connection
from types import TracebackType
from typing import Any

import numpy as np

from excit_cli.arrays import FloatArray
from excit_cli.errors import WorkerError
from excit_cli.signals_held import HELD, signals_held

# A batch of candidates in, (corrected vector, value) of each out, in order.
Work = Callable[[list[FloatArray]], list[tuple[FloatArray, float]]]


def available_cores() -> int:
    """Cores this process may run on (the affinity mask where the OS has one)."""
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1


def can_fork() -> bool:
    """Fork is used on Linux only (macOS's system libraries are not fork-safe)."""
    return sys.platform.startswith("linux") and "fork" in multiprocessing.get_all_start_methods()


# Held while a worker is forked: Python drops an exception raised in its fork handlers, so a
# Ctrl-C or SIGTERM arriving then would be lost; held, it arrives just after (in this process;
# a worker starts with them blocked and the held handlers, and sets its own).
_HELD = set(HELD)

# How often an idle worker checks that the process that forked it is still there [s].
_PARENT_CHECK_S = 1.0


def _serve(conn: Connection, work: Work, parent: int, inherited: list[Connection]) -> None:
    """Worker loop: a list of candidates in, their results out; None or EOF ends it.

    The worker ignores Ctrl-C (the main process handles it and ends the workers), drops the
    pipe ends it inherited from the main process (or it would keep them open and never see
    EOF), and ends by itself when the main process is gone, however it ended.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)  # the main process's handler raises
    signal.pthread_sigmask(signal.SIG_UNBLOCK, _HELD)  # held by the main process for the fork
    for other in inherited:
        other.close()
    try:
        while True:
            while not conn.poll(_PARENT_CHECK_S):
                if os.getppid() != parent:
                    return
            batch = conn.recv()
            if batch is None:
                return
            try:
                answer: object = work(batch)
            except Exception as exc:  # reported to the main process, in words
                answer = WorkerError(f"a worker process failed: {type(exc).__name__}: {exc}")
            conn.send(answer)
    except (EOFError, OSError):  # the main process closed the pipe or is gone
        return


class Pool:
    """``processes`` processes evaluating ``work`` on batches: use as a context manager.

    Calling the pool with a list of candidates returns their results in order; this process
    takes the first share, each worker one of the others. If a worker cannot be started
    (fork refused), the pool runs with the processes it has.

    Args:
        work: maps a batch of candidates to their (corrected vector, value), each result
            the same whatever else is in the batch; it must be deterministic.
        processes: processes in all, this one included (1 evaluates everything here).
    """

    def __init__(self, work: Work, processes: int) -> None:
        self.work = work
        self.processes = processes if can_fork() else 1
        self._workers: list[tuple[Any, Connection]] = []

    def __enter__(self) -> Pool:
        context = multiprocessing.get_context("fork")
        try:
            with signals_held():
                self._start(context)
        except BaseException:  # a signal held over the fork, raised at its end
            self.__exit__(None, None, None)  # __exit__ is not called when __enter__ raises
            raise
        self.processes = 1 + len(self._workers)
        return self

    def _start(self, context: Any) -> None:
        for _ in range(self.processes - 1):
            parent_end, child_end = context.Pipe()
            inherited = [parent_end] + [conn for _, conn in self._workers]
            process = context.Process(
                target=_serve, args=(child_end, self.work, os.getpid(), inherited), daemon=True
            )
            try:
                process.start()
            except OSError:
                parent_end.close()
                child_end.close()
                break
            child_end.close()  # the worker holds its end: EOF here means it is gone
            self._workers.append((process, parent_end))

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        for _, conn in self._workers:
            with contextlib.suppress(OSError):  # a worker already gone needs no goodbye
                conn.send(None)
            conn.close()
        for process, _ in self._workers:
            process.join(timeout=1.0)
            if process.is_alive():
                process.terminate()
                process.join()
        self._workers = []

    def __call__(self, batch: list[FloatArray]) -> list[tuple[FloatArray, float]]:
        shares = np.array_split(np.arange(len(batch)), 1 + len(self._workers))
        sent = []
        for (_, conn), share in zip(self._workers, shares[1:], strict=True):
            if share.size:
                try:
                    conn.send([batch[k] for k in share])
                except OSError as exc:
                    raise WorkerError("a worker process ended between evaluations") from exc
                sent.append(conn)
        results = self.work([batch[k] for k in shares[0]]) if shares[0].size else []
        # Every answer is read before any error is raised, so no pipe holds a stale one.
        answers: list[object] = []
        for conn in sent:
            try:
                answers.append(conn.recv())
            except (EOFError, OSError):
                answers.append(WorkerError("a worker process ended during an evaluation"))
        for answer in answers:
            if isinstance(answer, WorkerError):
                raise answer
            assert isinstance(answer, list)
            results.extend(answer)
        return results
