"""The metrics stage's entry: torque, conflict and driving metrics per curve and phase, and their aggregation.

``hsc metrics`` (:mod:`pipeline.metrics.cli`), ``hsc run`` and the tests call :func:`run`; the
work is :func:`pipeline.metrics.tables.run_metrics`'s.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass

from pipeline.metrics.step import OUT


@dataclass(frozen=True)
class Paths:
    """What the metrics stage reads and writes.

    Attributes
    ----------
    runs : str or None
        Folder of canonical runs; None: ``ingest.out_dir``.
    out : str
        The curve table (Parquet; the step's :data:`pipeline.metrics.step.OUT`); the table under
        every conflict definition is written beside it.
    conditions_out : str or None
        The condition table (CSV); None: ``condition_metrics.csv`` beside ``out``.
    """

    runs: str | None = None
    out: str = OUT
    conditions_out: str | None = None


def run(params, paths: Paths = Paths(), *, definition: str | None = None, workers: int | None = None,
        recompute: bool = False) -> int:
    """Compute the metrics of every run, write the three tables and say what was written.

    Parameters
    ----------
    params : pipeline.config.Params
        The validated parameters (``metrics``, ``segment``, ``road``, ``ingest``).
    paths : Paths
        Runs folder and output tables.
    definition : str, optional
        Conflict definition (default ``metrics.conflict_definition``; ``--definition``).
    workers : int, optional
        Parallel processes (default ``metrics.workers``; ``--workers``).
    recompute : bool
        Recompute every run (default: reuse the rows of runs whose content and parameters are unchanged).

    Returns
    -------
    int
        Exit status, 0.
    """
    import pandas as pd

    from pipeline.metrics.conflict import get_definition
    from pipeline.metrics.tables import run_metrics

    definition = definition or params.metrics.conflict_definition
    get_definition(definition)
    written = run_metrics(paths.runs or params.ingest.out_dir, paths.out, params.metrics, params.segment, params.road,
                          definition, paths.conditions_out, workers, reuse=not recompute, frame=params.ingest.frame)
    table = pd.read_parquet(written["curve_metrics"], columns=["run_id"])
    print(f"hsc metrics: {len(table)} curve-phase rows from {table['run_id'].nunique()} runs "
          f"(conflict definition {definition}) -> " + ", ".join(str(p) for p in written.values()), file=sys.stderr)
    if "condition_metrics" not in written:
        print("hsc metrics: no measured day-2 haptic curves; condition table not written", file=sys.stderr)
    return 0
