"""map_runs gives the same results locally, in a process pool and on a Dask cluster."""

import math

import pytest

from pipeline.errors import PipelineError
from pipeline.parallel import map_runs


def _work(x):
    return math.sqrt(x) + x


ITEMS = list(range(23))
EXPECTED = [math.sqrt(x) + x for x in ITEMS]


def test_serial_and_process_pool_keep_order():
    assert map_runs(_work, ITEMS, workers=1) == EXPECTED
    assert map_runs(_work, ITEMS, workers=2) == EXPECTED


def test_empty():
    assert map_runs(_work, [], workers=2) == []


def test_local_dask_cluster():
    distributed = pytest.importorskip("dask.distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        assert map_runs(_work, ITEMS, scheduler=cluster.scheduler_address) == EXPECTED


def test_unreachable_scheduler_is_a_clear_error():
    pytest.importorskip("dask.distributed")
    with pytest.raises(PipelineError, match="cannot reach the Dask scheduler"):
        map_runs(_work, ITEMS, scheduler="tcp://127.0.0.1:1")
