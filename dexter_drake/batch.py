"""Batch experiments: seeded trials run in parallel through a `concurrent.futures.Executor`.

By default trials run in a local process pool (``--jobs N``); with ``--scheduler ADDRESS`` they run
on a dask.distributed cluster through its `Client.get_executor()`, for users who outgrow one
machine (``pip install "dexter_drake[dask]"``). Results come back in the order of the inputs, so
a batch's report depends only on its seeds, never on which worker finished first.

Ctrl-C (KeyboardInterrupt in the main process) stops a batch at once: the pending trials are
cancelled, the pool's workers are terminated (they ignore SIGINT themselves, so the terminal's
Ctrl-C reaches them as no traceback), and the KeyboardInterrupt goes on to the caller, whose
`on_result` has seen every result that finished.
"""

from __future__ import annotations

import contextlib
import signal
import socket
import sys
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import Executor, ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from typing import Any

from dexter_drake.errors import DexterDrakeError


class BatchError(DexterDrakeError, RuntimeError):
    """A batch cannot run or finish: the scheduler, or a worker process that died."""


class SchedulerError(BatchError):
    """The dask scheduler cannot be reached or dask is not installed."""


@contextlib.contextmanager
def make_executor(jobs: int = 2, scheduler: str | None = None, timeout_s: float = 10.0,
                  tasks_per_worker: int | None = None) -> Iterator[Executor]:
    """A process pool of `jobs` workers, or the executor of the dask cluster at `scheduler`.

    `tasks_per_worker`: a pool worker is replaced after that many tasks (spawned afresh) — for
    whole inspections, whose stations and renderers a long-lived worker would accumulate (over a
    50-trial sweep, past 12 GB, until the kernel kills it)."""
    if scheduler is None:
        pool = ProcessPoolExecutor(max_workers=max(1, jobs), max_tasks_per_child=tasks_per_worker,
                                   initializer=_ignore_sigint)
        try:
            yield pool
        except BaseException:  # KeyboardInterrupt, or an error: nothing pending is worth running
            _stop_pool(pool)
            raise
        pool.shutdown(wait=True)
        return
    try:
        from dask.distributed import Client
    except ImportError:
        raise SchedulerError("--scheduler needs dask.distributed: pip install 'dexter_drake[dask]'") from None
    _probe(scheduler, timeout_s)
    try:
        client = Client(scheduler, timeout=timeout_s)
    except (OSError, ValueError, TypeError) as e:  # unreachable, or an address dask cannot parse
        raise SchedulerError(f"cannot reach the dask scheduler at {scheduler}: {e}") from None
    try:
        yield client.get_executor()
    finally:
        client.close()


def _probe(scheduler: str, timeout_s: float) -> None:
    """SchedulerError at once where nothing listens at a ``tcp://host:port`` scheduler address (dask's
    own client retries a refused connection until its timeout); other addresses are left to dask."""
    if not scheduler.startswith("tcp://"):
        return
    host, _, port = scheduler[len("tcp://"):].rstrip("/").rpartition(":")
    if not host or not port.isdigit():
        return
    try:
        socket.create_connection((host.strip("[]"), int(port)), timeout=timeout_s).close()
    except OSError as e:
        raise SchedulerError(f"cannot reach the dask scheduler at {scheduler}: {e}") from None


def _ignore_sigint() -> None:
    """A pool worker's initializer: the terminal's Ctrl-C goes to the whole process group, and the
    main process, not each worker, decides what it means (`_stop_pool`)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _stop_pool(pool: ProcessPoolExecutor, timeout_s: float = 1.0) -> None:
    """Cancel `pool`'s pending work and terminate its workers without waiting for running tasks."""
    processes = list((pool._processes or {}).values())  # the pool offers no public way to kill
    pool.shutdown(wait=False, cancel_futures=True)
    for process in processes:
        with contextlib.suppress(Exception):
            process.terminate()
    for process in processes:
        with contextlib.suppress(Exception):
            process.join(timeout_s)


def run_batch(function: Callable[[Any], Any], inputs: Sequence[Any], executor: Executor | None,
              label: str = "trials", progress: bool = True,
              on_result: Callable[[int, Any], None] | None = None) -> list[Any]:
    """`function(x)` for every x in `inputs` (in `executor`, or here when None), in input order.

    Shows a progress bar on stderr while it runs (tqdm) when `progress` and stderr is a terminal
    or `progress` is forced with the string "always". `on_result(i, result)` is called as each
    result arrives (in completion order), e.g. to save a long batch's results as it goes. When the
    loop is left by an exception (Ctrl-C's KeyboardInterrupt included), every pending task of
    `executor` is cancelled before the exception goes on.
    """
    show = progress == "always" or (progress and sys.stderr.isatty())
    bar = _progress_bar(len(inputs), label) if show else None
    results: list[Any] = [None] * len(inputs)
    try:
        if executor is None:
            for i, x in enumerate(inputs):
                results[i] = function(x)
                if on_result:
                    on_result(i, results[i])
                if bar:
                    bar.update(1)
            return results
        futures: dict = {}
        try:
            for i, x in enumerate(inputs):
                futures[executor.submit(function, x)] = i
            for future in as_completed(futures):
                try:
                    results[futures[future]] = future.result()
                except BrokenProcessPool as e:
                    raise BatchError(f"a worker process died ({e}); out of memory? try fewer --jobs"
                                     ) from None
                if on_result:
                    on_result(futures[future], results[futures[future]])
                if bar:
                    bar.update(1)
        except BaseException:
            for future in futures:
                future.cancel()
            raise
        return results
    finally:
        if bar:
            bar.close()


def _progress_bar(total: int, label: str):
    from tqdm import tqdm

    return tqdm(total=total, desc=label, unit="trial", file=sys.stderr, leave=False)
