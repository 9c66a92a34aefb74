"""The sensitivity stage's entry: the headline quantities under each alternative analysis reading.

``hsc sensitivity`` (:mod:`pipeline.sensitivity.cli`), ``hsc run`` and the tests call :func:`run`;
the work is :func:`pipeline.sensitivity.readings.sensitivity_table`'s and
:mod:`pipeline.sensitivity.figures`'.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass

from pipeline.sensitivity.step import FIGURES_DIR, OUT
from pipeline.workflow.paths import PROCESSED


@dataclass(frozen=True)
class Paths:
    """What the sensitivity stage reads and writes (the defaults are the step's).

    Attributes
    ----------
    runs : str or None
        Folder of canonical runs; None: ``ingest.out_dir``.
    out : str
        The table (CSV).
    figures_dir : str
        Where the figure goes.
    processed : str
        Folder of the classify and metrics stages' tables, reused as caches.
    """

    runs: str | None = None
    out: str = OUT
    figures_dir: str = FIGURES_DIR
    processed: str = PROCESSED


def run(params, paths: Paths = Paths(), *, workers: int | None = None, recompute: bool = False) -> int:
    """Recompute the headline quantities under every reading, write the table and its figure.

    Parameters
    ----------
    params : pipeline.config.Params
        The validated parameters (``sensitivity`` and the analysis sections it varies).
    paths : Paths
        Inputs and outputs.
    workers : int, optional
        Parallel processes (default ``sensitivity.workers``; ``--workers``).
    recompute : bool
        Recompute every run of every reading and redraw the figure.

    Returns
    -------
    int
        Exit status, 0.
    """
    from pipeline.io import write_csv
    from pipeline.sensitivity.figures import write_figures
    from pipeline.sensitivity.readings import sensitivity_table

    table = sensitivity_table(paths.runs or params.ingest.out_dir, params, paths.processed, workers=workers,
                              reuse=not recompute)
    write_csv(table, paths.out)
    synthetic = bool(table["synthetic"].any()) if len(table) else False
    files = write_figures(table, paths.figures_dir, params.stats.alpha, synthetic, params.figures, force=recompute)
    n_readings = table["reading"].nunique() - 1
    print(f"hsc sensitivity: {len(table)} rows ({n_readings} readings) -> {paths.out}; {len(files)} figure file(s) -> "
          f"{paths.figures_dir}", file=sys.stderr)
    return 0
