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


def _fails_at_57(x):
    if x == 57:
        raise PipelineError("item 57 is bad")
    return x


def test_runs_sent_in_chunks_keep_their_order_and_errors():
    """A pool task carries several runs (the parent's per-task cost); results stay in item order,
    an uneven last chunk included, and an error in the middle of a chunk still stops the map."""
    from pipeline.parallel import MAX_CHUNK, chunk_size

    items = list(range(211))
    assert 1 < chunk_size(len(items), 2) <= MAX_CHUNK and len(items) % chunk_size(len(items), 2)
    assert chunk_size(3, 2) == 1 and chunk_size(10_000, 2) == MAX_CHUNK
    assert map_runs(_work, items, workers=2) == [math.sqrt(x) + x for x in items]
    with pytest.raises(PipelineError, match="item 57"):
        map_runs(_fails_at_57, items, workers=2)


def _arrow_threads(_):
    import pyarrow

    return pyarrow.cpu_count()


def test_pool_workers_decode_with_one_arrow_thread():
    """The pool is the parallelism: Arrow's decoding threads in each worker would contend for
    the same cores; this process keeps its own."""
    import pyarrow

    before = pyarrow.cpu_count()
    assert set(map_runs(_arrow_threads, list(range(4)), workers=2)) == {1}
    assert pyarrow.cpu_count() == before


def _with_offset(x, shared):
    import os

    offset, parent = shared
    return x + offset, os.getpid() != parent  # computed in a worker (pool) or here (serial)


def test_shared_argument_serial_pool_and_dask():
    """``shared`` reaches every item: inherited by forked workers, passed along otherwise."""
    import os

    shared = (0.5, os.getpid())
    serial = map_runs(_with_offset, ITEMS, workers=1, shared=shared)
    pooled = map_runs(_with_offset, ITEMS, workers=2, shared=shared)
    assert [v for v, _ in serial] == [v for v, _ in pooled] == [x + 0.5 for x in ITEMS]
    assert not any(w for _, w in serial) and all(w for _, w in pooled)
    from pipeline import parallel

    assert parallel._SHARED == {}  # nothing left behind for later calls
    distributed = pytest.importorskip("dask.distributed")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        assert [v for v, _ in map_runs(_with_offset, ITEMS[:5], scheduler=cluster.scheduler_address, shared=shared)] == \
            [x + 0.5 for x in ITEMS[:5]]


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


def test_a_stage_on_a_local_dask_cluster_equals_local_processes(tmp_path):
    """The metrics stage run through a Dask cluster gives the same table as local processes."""
    distributed = pytest.importorskip("dask.distributed")
    import importlib.util
    from pathlib import Path

    import pandas as pd

    from pipeline import parallel
    from pipeline.config import parse_params
    from pipeline.metrics.tables import run_metrics

    spec = importlib.util.spec_from_file_location("synthetic_runs", Path(__file__).parents[1] / "metrics" / "synthetic_runs.py")
    runs_mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(runs_mod)
    runs_mod.write_known_runs(tmp_path / "runs", {"1": "R3L5", "2": "curve_cutters"}, [("R4L4", 0.5), ("R2L1", 0.92)])
    params = parse_params({"road": {"directions": runs_mod.DIRECTIONS}})
    args = (params.metrics, params.segment, params.road)
    run_metrics(tmp_path / "runs", tmp_path / "local.parquet", *args, workers=2, reuse=False)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        parallel.set_scheduler(cluster.scheduler_address)
        try:
            run_metrics(tmp_path / "runs", tmp_path / "dask.parquet", *args, reuse=False)
        finally:
            parallel.set_scheduler(None)
    local = pd.read_parquet(tmp_path / "local.parquet")
    remote = pd.read_parquet(tmp_path / "dask.parquet")
    assert len(local) == 2 * 4 * 2 * 2  # participants x runs x curves x phases
    pd.testing.assert_frame_equal(local, remote)


def _batch_work(xs, shared):
    import os

    return [(math.sqrt(x) + x + shared, len(xs), os.getpid()) for x in xs]


def test_a_batched_function_gets_whole_chunks_serial_pool_and_dask():
    """``batched``: one call per chunk (at most MAX_CHUNK items), results in item order."""
    from pipeline.parallel import MAX_CHUNK

    items = list(range(211))
    want = [math.sqrt(x) + x + 1.0 for x in items]
    for workers in (1, 2):
        got = map_runs(_batch_work, items, workers=workers, shared=1.0, batched=True)
        assert [v for v, _, _ in got] == want
        sizes = [n for _, n, _ in got]
        assert max(sizes) <= MAX_CHUNK and max(sizes) > 1  # several items per call
    distributed = pytest.importorskip("dask.distributed")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        got = map_runs(_batch_work, items[:40], scheduler=cluster.scheduler_address, shared=1.0, batched=True)
    assert [v for v, _, _ in got] == want[:40] and max(n for _, n, _ in got) > 1


def _drops_one(xs):
    return xs[:-1]


def test_a_batched_function_must_return_one_result_per_item():
    with pytest.raises(RuntimeError, match="returned 15 results for 16 items"):
        map_runs(_drops_one, list(range(40)), workers=1, batched=True)
