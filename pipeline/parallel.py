"""Running per-run work in parallel: local processes by default, a Dask cluster on request.

Every per-run stage maps one function over its runs through :func:`map_runs`, so the same
stage scales from a laptop (process pool, progress bar) to a Dask distributed cluster
(``--scheduler tcp://host:8786``) without code changes. The function and its arguments must
be picklable (module-level functions, plain data).

The local pool belongs to the command that started it:

* Ctrl-C, SIGTERM, an error in one run, or a full disk stop the whole pool at once: the workers
  are told to stop (SIGTERM; each removes its unfinished files, see
  :func:`pipeline.io.remove_unfinished_files`) and killed after :data:`STOP_GRACE_S`, queued runs
  are dropped, and the exception propagates (``hsc`` turns it into one line and exit status
  130 / 143 / 2).
* Workers ignore Ctrl-C themselves (the terminal sends it to the whole process group; the
  parent decides) and exit when their parent dies, even by SIGKILL: on Linux the kernel sends
  them SIGTERM (``prctl(PR_SET_PDEATHSIG)``), elsewhere a watcher thread notices the new parent
  process id within :data:`ORPHAN_POLL_S`.

Dask workers (``--scheduler``) are not the pool's: an interrupted command cancels its tasks on
the cluster and leaves the workers running.
"""

from __future__ import annotations

import contextlib
import ctypes
import ctypes.util
import functools
import multiprocessing
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Any, TypeVar

from tqdm import tqdm

from pipeline.errors import PipelineError, need_extra, take_resource_error

T = TypeVar("T")

#: Set by the CLI (``--scheduler``); None = local processes.
_SCHEDULER: str | None = os.environ.get("HSC_SCHEDULER") or None

#: Seconds a stopped worker has to remove its unfinished files before it is killed.
STOP_GRACE_S = 2.0
#: Seconds between a worker's checks that its parent is still alive (where prctl is missing).
ORPHAN_POLL_S = 0.5

_PR_SET_PDEATHSIG = 1  # linux/prctl.h


def set_scheduler(address: str | None) -> None:
    global _SCHEDULER
    _SCHEDULER = address or None


def progress_shown(progress: bool = True) -> bool:
    """Whether a progress bar is drawn: asked for, and stderr is a terminal or ``HSC_PROGRESS=1``
    (``HSC_PROGRESS=0`` hides it even on a terminal)."""
    flag = os.environ.get("HSC_PROGRESS")
    if not progress or flag == "0":
        return False
    return flag == "1" or sys.stderr.isatty()


def progress_bar(items, *, desc: str, total: int | None = None, unit: str = "run", progress: bool = True):
    """``items`` wrapped in a progress bar on stderr when :func:`progress_shown`."""
    return tqdm(items, desc=desc, total=total, unit=unit, disable=not progress_shown(progress), file=sys.stderr)


def default_workers(requested: int = 0) -> int:
    return requested if requested > 0 else max(1, os.cpu_count() or 1)


# -- in the worker ----------------------------------------------------------------------------
def _leave(status: int) -> None:
    """End this worker now, without leaving half-written files."""
    from pipeline.io import remove_unfinished_files

    remove_unfinished_files()
    os._exit(status)


def _on_stop_signal(signum, frame) -> None:  # noqa: ARG001 (signal handler signature)
    _leave(128 + signum)


def _parent_death_signal(signum: int) -> bool:
    """Ask the Linux kernel to send ``signum`` to this process when its parent dies."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        return _libc().prctl(_PR_SET_PDEATHSIG, signum, 0, 0, 0) == 0
    except (OSError, AttributeError):
        return False


@functools.lru_cache(maxsize=1)
def _libc() -> ctypes.CDLL:
    # found once per process: ctypes.util.find_library runs `ldconfig -p` (~1.5 ms), and every
    # pool worker asks for prctl; a forked worker inherits the parent's answer
    return ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)


def _watch_parent(parent_pid: int) -> None:
    while True:
        if os.getppid() != parent_pid:
            _leave(128 + signal.SIGTERM)
        time.sleep(ORPHAN_POLL_S)


def _init_worker(parent_pid: int) -> None:
    """Initializer of every local worker: stop with the parent, never on their own at Ctrl-C."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, _on_stop_signal)
    with contextlib.suppress(ValueError, OSError, AttributeError):
        signal.signal(signal.SIGHUP, _on_stop_signal)
    _parent_death_signal(signal.SIGTERM)
    if os.getppid() != parent_pid:  # the parent died before prctl took effect
        _leave(128 + signal.SIGTERM)
    threading.Thread(target=_watch_parent, args=(parent_pid,), daemon=True, name="hsc-orphan-watch").start()
    # the pool is the parallelism: Arrow's own decoding threads in every worker only contend
    # for the same cores (the metrics of the demo ran ~10 % slower with them)
    if "pyarrow" in sys.modules:
        sys.modules["pyarrow"].set_cpu_count(1)


def _run_one(func: Callable[..., T], item: Any) -> T:
    """``func(item)``, re-raising a resource error (disk full, ...) that ``func`` caught.

    A per-run function may return its run's errors instead of raising them (the ingest
    reports every bad run at once); a full disk is not the run's fault and stops the stage.
    """
    take_resource_error()
    result = func(item)
    noted = take_resource_error()
    if noted is not None:
        raise noted
    return result


def _run_chunk(func: Callable[..., T], items: Sequence[Any]) -> list[T]:
    return [_run_one(func, it) for it in items]


def _run_batch(func: Callable[..., list[T]], items: Sequence[Any]) -> list[T]:
    """``func(items)``, a batched function's results of a chunk (checked: one per item)."""
    results = _run_one(func, list(items))
    if len(results) != len(items):
        raise RuntimeError(f"a batched function returned {len(results)} results for {len(items)} items")
    return list(results)


# -- in the parent ----------------------------------------------------------------------------
#: Most items sent to a local worker at once. A task costs ~0.3 ms of pickling and queueing in
#: the parent, which shares the cores with the workers: per-run stages whose runs take a few
#: milliseconds lost a fifth of the second core to it. Small enough to balance the workers' load.
MAX_CHUNK = 16


def chunk_size(n_items: int, n_workers: int) -> int:
    """Items per task: about 8 tasks per worker, at most :data:`MAX_CHUNK` items each."""
    return max(1, min(MAX_CHUNK, n_items // (8 * n_workers)))


def _stop_pool(pool: ProcessPoolExecutor) -> None:
    """Stop every worker of ``pool`` now (SIGTERM, then SIGKILL after the grace) and drop queued runs."""
    processes = list((getattr(pool, "_processes", None) or {}).values())
    for proc in processes:
        with contextlib.suppress(Exception):
            if proc.is_alive():
                proc.terminate()
    deadline = time.monotonic() + STOP_GRACE_S
    for proc in processes:
        with contextlib.suppress(Exception):
            proc.join(max(0.0, deadline - time.monotonic()))
    for proc in processes:
        with contextlib.suppress(Exception):
            if proc.is_alive():
                proc.kill()
                proc.join(1.0)
    # the killed workers' pipes are gone: the executor's exit hook must not print a traceback
    # ("Exception ignored ... BrokenPipeError") when it wakes the pool's manager thread
    wakeup = getattr(pool, "_executor_manager_thread_wakeup", None)
    if wakeup is not None:
        original = wakeup.wakeup

        def quiet_wakeup() -> None:
            with contextlib.suppress(OSError, ValueError):
                original()

        wakeup.wakeup = quiet_wakeup
    pool.shutdown(wait=False, cancel_futures=True)


def _local_context():
    # fork: the workers are this process's children (their parent's death is what they watch)
    methods = multiprocessing.get_all_start_methods()
    return multiprocessing.get_context("fork" if "fork" in methods else None)


#: ``shared`` arguments of the running map_runs calls, inherited by forked workers (by token)
_SHARED: dict[int, Any] = {}


def _with_shared(func: Callable[..., T], shared: Any) -> Callable[[Any], T]:
    return functools.partial(_call_shared, func, shared)


def _call_shared(func: Callable[..., T], shared: Any, item: Any) -> T:
    return func(item, shared)


def _call_inherited(func: Callable[..., T], token: int, item: Any) -> T:
    return func(item, _SHARED[token])


def map_runs(
    func: Callable[..., T],
    items: Sequence[Any],
    *,
    workers: int = 0,
    desc: str = "runs",
    scheduler: str | None = None,
    progress: bool = True,
    shared: Any = None,
    batched: bool = False,
) -> list[T]:
    """``[func(item) for item in items]``, in parallel, results in the order of ``items``.

    ``shared``: an argument common to every item (a road, the stage's parameters): then
    ``func(item, shared)`` is called. Forked local workers inherit it instead of receiving a
    pickled copy with every item (a road's geometry is ~0.6 MB: over a thousand runs, pickling
    it cost more than some stages' work).

    Exceptions raised by ``func`` propagate, and stop the other runs at once; to keep going
    past a bad item, let ``func`` catch and return its error (as the ingest stage does, to
    report every bad run at once). A :class:`~pipeline.errors.ResourceError` (disk full,
    read-only folder, missing permission) always stops the stage, even when ``func`` caught it.

    ``batched``: ``func`` takes a list of items (and ``shared``) and returns their results in
    order; it is called once per chunk (:func:`chunk_size`, at most :data:`MAX_CHUNK` items),
    for work whose per-call overhead a batch shares (the curve metrics).
    """
    items = list(items)
    if not items:
        return []
    address = scheduler or _SCHEDULER
    show = progress_shown(progress)
    n = min(default_workers(workers), len(items))
    if address:
        call = func if shared is None else _with_shared(func, shared)
        if not batched:
            return _map_dask(call, items, address, desc, show)
        chunks = [items[i:i + MAX_CHUNK] for i in range(0, len(items), MAX_CHUNK)]
        return [r for chunk in _map_dask(functools.partial(_run_batch, call), chunks, address, desc, show) for r in chunk]
    if n == 1:
        call = func if shared is None else _with_shared(func, shared)
        if batched:
            size = min(MAX_CHUNK, len(items))
            results = []
            with tqdm(total=len(items), desc=desc, unit="run", disable=not show, file=sys.stderr) as bar:
                for i in range(0, len(items), size):
                    results.extend(_run_batch(call, items[i:i + size]))
                    bar.update(min(size, len(items) - i))
            return results
        return [_run_one(call, it) for it in tqdm(items, desc=desc, unit="run", disable=not show, file=sys.stderr)]
    results: list[Any] = [None] * len(items)
    context = _local_context()
    token = id(items)
    if shared is None:
        call = func
    elif context.get_start_method() == "fork":
        _SHARED[token] = shared  # before the pool forks its workers
        call = functools.partial(_call_inherited, func, token)
    else:
        call = _with_shared(func, shared)
    if sys.platform.startswith("linux") and context.get_start_method() == "fork":
        with contextlib.suppress(OSError):
            _libc()  # found here once, not in every worker
    pool = ProcessPoolExecutor(max_workers=n, mp_context=context, initializer=_init_worker, initargs=(os.getpid(),))
    size = chunk_size(len(items), n)
    run_chunk = _run_batch if batched else _run_chunk
    try:
        futures = {pool.submit(run_chunk, call, items[i:i + size]): i for i in range(0, len(items), size)}
        with tqdm(total=len(items), desc=desc, unit="run", disable=not show, file=sys.stderr) as bar:
            for fut in as_completed(futures):
                chunk = fut.result()
                results[futures[fut]:futures[fut] + len(chunk)] = chunk
                bar.update(len(chunk))
    except BaseException:
        _stop_pool(pool)
        raise
    finally:
        _SHARED.pop(token, None)
    pool.shutdown(wait=True)
    return results


def _map_dask(func: Callable[..., T], items: list[Any], address: str, desc: str, show: bool) -> list[T]:
    distributed = need_extra("dask.distributed", "dask", "--scheduler (a Dask cluster)")
    Client, dask_completed = distributed.Client, distributed.as_completed
    try:
        client = Client(address, timeout="4s")
    except (OSError, TimeoutError) as err:
        raise PipelineError(f"cannot reach the Dask scheduler at {address}: {err}",
                            hint="start one with `dask scheduler` and workers with `dask worker ADDRESS`") from None
    futures = []
    try:
        futures = client.map(_run_one, [func] * len(items), items, pure=False)
        index = {f.key: i for i, f in enumerate(futures)}
        results: list[Any] = [None] * len(items)
        for fut in tqdm(dask_completed(futures), total=len(items), desc=f"{desc} (dask)", unit="run", disable=not show, file=sys.stderr):
            results[index[fut.key]] = fut.result()
        return results
    except BaseException:
        # the cluster's workers are not ours: cancel this command's tasks, leave the workers up
        with contextlib.suppress(Exception):
            client.cancel(futures)
        raise
    finally:
        client.close()
