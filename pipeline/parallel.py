"""Running per-run work in parallel: local processes by default, a Dask cluster on request.

Every per-run stage maps one function over its runs through :func:`map_runs`, so the same
stage scales from a laptop (process pool, progress bar) to a Dask distributed cluster
(``--scheduler tcp://host:8786``) without code changes. The function and its arguments must
be picklable (module-level functions, plain data).
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Any, TypeVar

from tqdm import tqdm

from pipeline.errors import PipelineError

T = TypeVar("T")

#: Set by the CLI (``--scheduler``); None = local processes.
_SCHEDULER: str | None = os.environ.get("HSC_SCHEDULER") or None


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


def map_runs(
    func: Callable[..., T],
    items: Sequence[Any],
    *,
    workers: int = 0,
    desc: str = "runs",
    scheduler: str | None = None,
    progress: bool = True,
) -> list[T]:
    """``[func(item) for item in items]``, in parallel, results in the order of ``items``.

    Exceptions raised by ``func`` propagate; to keep going past a bad item, let ``func``
    catch and return its error (as the ingest stage does, to report every bad run at once).
    """
    items = list(items)
    if not items:
        return []
    address = scheduler or _SCHEDULER
    show = progress_shown(progress)
    if address:
        return _map_dask(func, items, address, desc, show)
    n = min(default_workers(workers), len(items))
    if n == 1:
        return [func(it) for it in tqdm(items, desc=desc, unit="run", disable=not show, file=sys.stderr)]
    results: list[Any] = [None] * len(items)
    with ProcessPoolExecutor(max_workers=n) as pool:
        futures = {pool.submit(func, it): i for i, it in enumerate(items)}
        for fut in tqdm(as_completed(futures), total=len(items), desc=desc, unit="run", disable=not show, file=sys.stderr):
            results[futures[fut]] = fut.result()
    return results


def _map_dask(func: Callable[..., T], items: list[Any], address: str, desc: str, show: bool) -> list[T]:
    try:
        from dask.distributed import Client, as_completed as dask_completed
    except ImportError:
        raise PipelineError("--scheduler needs dask.distributed", hint="pip install 'hsc-pipeline[dask]'") from None
    try:
        client = Client(address, timeout="4s")
    except (OSError, TimeoutError) as err:
        raise PipelineError(f"cannot reach the Dask scheduler at {address}: {err}",
                            hint="start one with `dask scheduler` and workers with `dask worker ADDRESS`") from None
    try:
        futures = client.map(func, items, pure=False)
        index = {f.key: i for i, f in enumerate(futures)}
        results: list[Any] = [None] * len(items)
        for fut in tqdm(dask_completed(futures), total=len(items), desc=f"{desc} (dask)", unit="run", disable=not show, file=sys.stderr):
            results[index[fut.key]] = fut.result()
        return results
    finally:
        client.close()
