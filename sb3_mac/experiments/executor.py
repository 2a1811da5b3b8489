"""Executors: how the experiments run many jobs. The runner asks an executor for results; nothing else forks.

An :class:`Executor` applies one importable function to many items and yields ``(item, output)`` pairs as they
finish, ``output`` being the exception where a job raised (or its worker died). It neither reads nor writes
any result file: the caller (the runner, one writer) does that, in its own process.

:class:`LocalPool` is the first executor: a pool of fresh ("spawn") worker processes on this machine, or this
process itself with ``workers=0``.
"""

from __future__ import annotations

import multiprocessing
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Protocol, TypeVar, runtime_checkable

Item = TypeVar("Item")
Output = TypeVar("Output")
#: A job: an importable function of one item.
Job = Callable[[Item], Output]
#: Asked before each job starts: True once no further job may start.
StopAsking = Callable[[], bool] | None
#: ``(item, output)`` pairs as the jobs finish, the exception in place of the output where one raised.
Results = Iterator[tuple[Item, Output | BaseException]]


@runtime_checkable
class Executor(Protocol):
    """Runs ``function`` over ``items``; see the module docstring."""

    def map(self, function: Job, items: Sequence[Item], should_stop: StopAsking = None) -> Results:
        """Yield ``(item, function(item))`` for every item, in the order they finish; a job that raised
        yields its exception instead of an output. ``function`` must be importable (picklable by name).

        Once ``should_stop()`` returns True (it is asked before each job starts and after each one finishes),
        no further job starts; the jobs already running are still waited for and yielded, so nothing that
        was computed is lost."""
        ...


def single_thread() -> None:
    """A worker's initializer: one thread for torch and OpenCV. Each job is small and serial, and the
    workers already use every core (several threads a worker only contend)."""
    import torch as th

    th.set_num_threads(1)
    try:
        import cv2
    except ImportError:  # pragma: no cover (a dependency, but a worker that needs none of it may lack it)
        return
    cv2.setNumThreads(1)


class LocalPool:
    """The local executor: ``workers`` fresh processes (``spawn``), or this process with ``workers=0``.

    Workers are started fresh, so nothing of the caller's state (threads, open envs, torch's thread pool)
    leaks into them, and each runs :func:`single_thread` first.

    :param workers: worker processes; 0 runs every job in this process, one after another.
    :param initializer: run once in each worker before its first job (default :func:`single_thread`);
        with ``workers=0`` it is not run (this process keeps its own settings).
    """

    def __init__(self, workers: int = 2, initializer: Callable[[], None] | None = single_thread) -> None:
        if isinstance(workers, bool) or not isinstance(workers, int) or workers < 0:
            raise ValueError(f"workers must be an integer >= 0 (0: in this process), got {workers!r}")
        self.workers = workers
        self.initializer = initializer

    def __repr__(self) -> str:
        return f"LocalPool(workers={self.workers})"

    def map(self, function: Job, items: Sequence[Item], should_stop: StopAsking = None) -> Results:
        """See :meth:`Executor.map`."""
        stop = should_stop or (lambda: False)
        if self.workers == 0:
            for item in items:
                if stop():
                    return
                try:
                    yield item, function(item)
                except Exception as error:
                    yield item, error
            return
        context = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(max_workers=self.workers, mp_context=context, initializer=self.initializer) as pool:
            futures = {pool.submit(function, item): item for item in items}
            try:
                stopped = False
                for future in as_completed(futures):
                    if future.cancelled():
                        continue
                    try:
                        yield futures[future], future.result()
                    except Exception as error:  # the job raised, or its worker died
                        yield futures[future], error
                    if not stopped and stop():  # start nothing more; the running ones still arrive
                        stopped = True
                        for pending in futures:
                            pending.cancel()
            finally:  # the caller stopped early (an interrupt): start nothing more
                for future in futures:
                    future.cancel()


def executor_for(workers: int | Executor) -> Executor:
    """An executor from a command's ``--workers`` value (a :class:`LocalPool`), or the executor given."""
    if isinstance(workers, int) and not isinstance(workers, bool):
        return LocalPool(workers)
    if isinstance(workers, Executor):
        return workers
    raise ValueError(f"expected a number of workers (an integer >= 0) or an Executor, got {workers!r}")
