"""Batch experiments: seeded trials run in parallel through a `concurrent.futures.Executor`.

By default trials run in a local process pool (``--jobs N``); with ``--scheduler ADDRESS`` they run
on a dask.distributed cluster through its `Client.get_executor()`, for users who outgrow one
machine (``pip install "dexter_drake[dask]"``). Results come back in the order of the inputs, so
a batch's report depends only on its seeds, never on which worker finished first.
"""

from __future__ import annotations

import contextlib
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
        with ProcessPoolExecutor(max_workers=max(1, jobs), max_tasks_per_child=tasks_per_worker) as pool:
            yield pool
        return
    try:
        from dask.distributed import Client
    except ImportError:
        raise SchedulerError("--scheduler needs dask.distributed: pip install 'dexter_drake[dask]'") from None
    try:
        client = Client(scheduler, timeout=timeout_s)
    except (OSError, ValueError, TypeError) as e:  # unreachable, or an address dask cannot parse
        raise SchedulerError(f"cannot reach the dask scheduler at {scheduler}: {e}") from None
    try:
        yield client.get_executor()
    finally:
        client.close()


def run_batch(function: Callable[[Any], Any], inputs: Sequence[Any], executor: Executor | None,
              label: str = "trials", progress: bool = True,
              on_result: Callable[[int, Any], None] | None = None) -> list[Any]:
    """`function(x)` for every x in `inputs` (in `executor`, or here when None), in input order.

    Shows a progress bar on stderr while it runs (tqdm) when `progress` and stderr is a terminal
    or `progress` is forced with the string "always". `on_result(i, result)` is called as each
    result arrives (in completion order), e.g. to save a long batch's results as it goes.
    """
    show = progress == "always" or (progress and sys.stderr.isatty())
    bar = _progress_bar(len(inputs), label) if show else None
    results: list[Any] = [None] * len(inputs)
    if executor is None:
        for i, x in enumerate(inputs):
            results[i] = function(x)
            if on_result:
                on_result(i, results[i])
            if bar:
                bar.update(1)
    else:
        futures = {executor.submit(function, x): i for i, x in enumerate(inputs)}
        for future in as_completed(futures):
            try:
                results[futures[future]] = future.result()
            except BrokenProcessPool as e:
                raise BatchError(f"a worker process died ({e}); out of memory? try fewer --jobs") from None
            if on_result:
                on_result(futures[future], results[futures[future]])
            if bar:
                bar.update(1)
    if bar:
        bar.close()
    return results


def _progress_bar(total: int, label: str):
    from tqdm import tqdm

    return tqdm(total=total, desc=label, unit="trial", file=sys.stderr, leave=False)
