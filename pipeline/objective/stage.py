"""The objective stage's entry: the mixed ANOVAs of the objective measures, the conflict-definition comparison, figures.

``hsc objective`` (:mod:`pipeline.objective.cli`), ``hsc run`` and the tests call :func:`run`;
the work is :mod:`pipeline.objective.tables`' (``run_tables``, ``run_figures``).
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path

from pipeline.metrics.step import CONDITIONS, CONFLICTS
from pipeline.objective.step import FIGURES_DIR
from pipeline.workflow.paths import PROCESSED, RUNS, TABLES


@dataclass(frozen=True)
class Paths:
    """What the objective stage reads and writes (the defaults are the step's).

    Attributes
    ----------
    conditions : str
        The metrics stage's condition table.
    conflicts : str
        The metrics stage's table under every conflict definition (the comparison is skipped without it).
    labels : str
        The classify stage's driver labels (for the figures).
    runs : str
        Folder of canonical runs (for the figures).
    tables : str
        Where the tables go.
    figures : str
        Where the figures go.
    """

    conditions: str = CONDITIONS
    conflicts: str = CONFLICTS
    labels: str = f"{PROCESSED}/driver_labels.csv"
    runs: str = RUNS
    tables: str = TABLES
    figures: str = FIGURES_DIR


def run(params, paths: Paths = Paths(), *, figures: bool = True, recompute: bool = False) -> int:
    """Write the ANOVA tables and (unless ``figures`` is False) the figures; say what was written.

    Parameters
    ----------
    params : pipeline.config.Params
        The validated parameters (``objective``, ``stats``, ``metrics``, ``segment``, ``road``,
        ``ingest``, ``design``, ``figures``).
    paths : Paths
        Inputs and output folders.
    figures : bool
        Draw the figures (``--no-figures``: tables only).
    recompute : bool
        Recompute every table and redraw every figure (default: keep those whose data are unchanged).

    Returns
    -------
    int
        Exit status, 0.
    """
    import pandas as pd

    from pipeline.objective.tables import left_out, read_conditions, run_figures, run_tables
    from pipeline.road.geometry import road_from_config

    conditions = read_conditions(paths.conditions)
    conflicts = pd.read_parquet(paths.conflicts) if Path(paths.conflicts).exists() else None
    if conflicts is None:
        print(f"hsc objective: {paths.conflicts} not found; conflict definitions not compared", file=sys.stderr)
    written = run_tables(conditions, params.objective, params.stats, paths.tables, paths.conditions, conflicts,
                         params.metrics.aggregate, force=recompute, design=params.design)
    for why in left_out(params.design).values():
        print(f"hsc objective: {why}", file=sys.stderr)
    n = len(params.objective.measures) * 4
    print(f"hsc objective: {n} ANOVAs and their pairwise comparisons -> " + ", ".join(str(p) for p in written.values()), file=sys.stderr)
    if figures:
        from pipeline.objective.posthoc import figure_pairwise, figure_specs

        pairwise = pd.read_csv(written["pairwise"]) if "pairwise" in written else None
        figs = run_figures(conditions, params.objective, paths.figures, runs_dir=paths.runs, labels_path=paths.labels,
                           metrics_cfg=params.metrics, segment_cfg=params.segment,
                           road=road_from_config(params.road, params.ingest.frame),
                           force=recompute, design=params.design, figures_cfg=params.figures,
                           pairwise=figure_pairwise(pairwise, figure_specs(params.objective, params.design)))
        print(f"hsc objective: {len(figs)} figure files -> {paths.figures}", file=sys.stderr)
    return 0
