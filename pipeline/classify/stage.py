"""The classify stage's entry: the 7-class classification of every curve, driver classes and labels, figures.

``hsc classify`` (:mod:`pipeline.classify.cli`), ``hsc run`` and the tests call :func:`run`; the
work is :func:`pipeline.classify.tables.run_classify`'s and :mod:`pipeline.classify.figures`'.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass

from pipeline.classify.step import OUT
from pipeline.workflow.paths import FIGURES


@dataclass(frozen=True)
class Paths:
    """What the classify stage reads and writes.

    Attributes
    ----------
    runs : str or None
        Folder of canonical runs; None: ``ingest.out_dir``.
    out : str
        The per-curve table (CSV; the step's :data:`pipeline.classify.step.OUT`); the driver
        tables are written beside it.
    figures_dir : str
        Where the figures go. ``hsc classify``'s documented default is the figures folder
        itself; the step passes its own subfolder (:data:`pipeline.classify.step.FIGURES_DIR`).
    """

    runs: str | None = None
    out: str = OUT
    figures_dir: str = FIGURES


def run(params, paths: Paths = Paths(), *, figures: bool = True, recompute: bool = False) -> int:
    """Classify every curve, write the class tables and (unless ``figures`` is False) the figures.

    Parameters
    ----------
    params : pipeline.config.Params
        The validated parameters (``classify``, ``segment``, ``road``, ``ingest``, ``metrics``,
        ``design``, ``figures``).
    paths : Paths
        Runs folder, curve table, figures folder.
    figures : bool
        Draw the figures (``--no-figures``: tables only).
    recompute : bool
        Classify every run and redraw every figure (default: keep what is unchanged).

    Returns
    -------
    int
        Exit status, 0.
    """
    from pipeline.classify.tables import run_classify
    from pipeline.road.geometry import road_from_config

    runs_dir = paths.runs or params.ingest.out_dir
    tables = run_classify(runs_dir, paths.out, params.classify, params.segment,
                          road_from_config(params.road, params.ingest.frame), params.road,
                          reuse=not recompute, day2_runs=params.metrics.day2_runs, design=params.design)
    curves = tables["curves"]
    reasons = curves.loc[curves["class"] == 0, "reason"].value_counts()
    print(f"hsc classify: {len(curves)} curves of {curves['run_id'].nunique()} runs -> {paths.out}; "
          f"{len(tables['driver_labels'])} drivers labelled"
          + (f"; unclassified: {', '.join(f'{n} {r}' for r, n in reasons.items())}" if len(reasons) else ""),
          file=sys.stderr)
    for note in tables["notes"]:
        print(f"hsc classify: {note}", file=sys.stderr)
    if figures:
        from pipeline.classify.figures import write_figures

        synthetic = bool(curves["synthetic"].astype(bool).any()) if len(curves) else False
        files = write_figures(tables, paths.figures_dir, synthetic, force=recompute, cfg=params.figures,
                              design=params.design)
        print(f"hsc classify: {len(files)} figure files -> {paths.figures_dir}", file=sys.stderr)
    return 0
