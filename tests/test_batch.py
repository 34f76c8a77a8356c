"""Batches run in a process pool or on a dask cluster and come back in input order."""

from __future__ import annotations

import pytest

from dexter_drake.batch import SchedulerError, make_executor, run_batch


def _square_after_sleep(x: int) -> int:
    import time

    time.sleep(0.05 * (3 - x % 3))  # finish out of order
    return x * x


def test_process_pool_keeps_input_order():
    with make_executor(jobs=2) as pool:
        assert run_batch(_square_after_sleep, list(range(6)), pool, progress=False) == [
            0, 1, 4, 9, 16, 25]


def test_dask_local_cluster_executor():
    distributed = pytest.importorskip("dask.distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster:
        with make_executor(scheduler=cluster.scheduler_address) as executor:
            assert run_batch(_square_after_sleep, list(range(5)), executor, progress=False) == [
                0, 1, 4, 9, 16]


def test_unreachable_scheduler_is_a_clear_error():
    pytest.importorskip("dask.distributed")
    with pytest.raises(SchedulerError, match="cannot reach the dask scheduler"):
        with make_executor(scheduler="tcp://127.0.0.1:1", timeout_s=1.0):
            pass
