"""The subjective stage's declaration: its command, inputs, outputs and params sections (pipeline.workflow.stages assembles the graph from these)."""

from __future__ import annotations

from pipeline.workflow.stages import Stage
from pathlib import Path

from pipeline.workflow.paths import ADDED, FIGURES, REPORTS, TABLES

OUTPUT_TABLES = ("subjective_kruskal.csv", "subjective_friedman.csv", "subjective_descriptives.csv",
                 "subjective_reliability.csv", "subjective_wilcoxon.csv")
DUNN_TABLE = "subjective_dunn.csv"  # Dunn's tests between groups: only with more than two groups
OUTPUT_FIGURES = ("cars", "satisfaction_usefulness")  # one file per format of the figures section


def declare(params) -> Stage | None:
    """Only when the experiment has questionnaires (``experiment.questionnaires``)."""
    data = params.experiment.questionnaires
    if data is None:
        return None
    participants = (Path(params.experiment.manifest).parent / "participants.csv").as_posix()
    # the added participants' participants.csv and questionnaires.csv are read too (pipeline.subjective.sources)
    deps = ((data,) if params.experiment.source == "synthetic" else (data, participants)) + (ADDED,)
    tables = (*OUTPUT_TABLES, *((DUNN_TABLE,) if len(params.design.groups) > 2 else ()))
    return Stage(
        "subjective", f"hsc subjective --data {data} --out-dir {REPORTS}", deps=deps,
        params=("subjective", "design", "experiment", "figures"),
        outs=(*(f"{TABLES}/{name}" for name in tables),
              *(f"{FIGURES}/{name}.{fmt}" for name in OUTPUT_FIGURES for fmt in params.figures.formats)),
        code=("pipeline.subjective", "pipeline.stats", "pipeline.figures", "pipeline.ingest.manifest"),
        description="CARS and Van der Laan: Kruskal-Wallis (Holm over the table), Friedman, pairwise Wilcoxon, Dunn, reliability, figures",
    )
