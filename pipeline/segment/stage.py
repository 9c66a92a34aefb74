"""The segment stage's entry: the per-curve table of all canonical runs.

``hsc segment`` (:mod:`pipeline.segment.cli`), ``hsc run`` and the tests call :func:`run`; the
work is :func:`pipeline.segment.curves.run_segment`'s.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass

from pipeline.segment.step import OUT


@dataclass(frozen=True)
class Paths:
    """What the segment stage reads and writes.

    Attributes
    ----------
    runs : str or None
        Folder of canonical runs; None: ``ingest.out_dir``.
    out : str
        The per-curve table (CSV; default the step's output, :data:`pipeline.segment.step.OUT`).
    """

    runs: str | None = None
    out: str = OUT


def run(params, paths: Paths = Paths(), *, recompute: bool = False) -> int:
    """Segment every run into curves and their phases, write the table and say how many.

    Parameters
    ----------
    params : pipeline.config.Params
        The validated parameters (``segment``, ``road``, ``ingest``).
    paths : Paths
        Runs folder and output table.
    recompute : bool
        Segment every run (default: keep the rows of runs whose content and parameters are unchanged).

    Returns
    -------
    int
        Exit status, 0.
    """
    from pipeline.road.geometry import road_from_config
    from pipeline.segment.curves import run_segment

    runs_dir = paths.runs or params.ingest.out_dir
    table = run_segment(runs_dir, paths.out, params.segment, road_from_config(params.road, params.ingest.frame),
                        reuse=not recompute)
    n_runs = table["run_id"].nunique() if len(table) else 0
    n_incomplete = int((~table["complete"].astype(bool)).sum()) if len(table) else 0
    print(f"hsc segment: {len(table)} curves from {n_runs} runs -> {paths.out}"
          + (f" ({n_incomplete} incomplete)" if n_incomplete else ""), file=sys.stderr)
    return 0
