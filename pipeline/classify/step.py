"""The classify stage's declaration: its command, inputs, outputs and params sections (pipeline.workflow.stages assembles the graph from these)."""

from __future__ import annotations

from pipeline.workflow.stages import Stage
from pipeline.workflow.paths import FIGURES, PROCESSED, RUNS

OUT = f"{PROCESSED}/curves.csv"
FIGURES_DIR = f"{FIGURES}/classify"
TABLES = ("driver_classes.csv", "driver_labels.csv", "reclassification.csv", "reclassification_drivers.csv",
          "consistency_by_group.csv", "classification_table_xv.csv", "reclassification_shares.csv")


def declare(params) -> Stage | None:
    """Classification needs a manual session (the drivers' natural trajectories)."""
    if params.design.sessions.manual is None:
        return None
    return Stage(
        "classify", f"hsc classify --runs {RUNS} --out {OUT} --figures-dir {FIGURES_DIR}",
        deps=(RUNS,), params=("classify", "segment", "road", "ingest", "design", "metrics", "figures"),
        outs=(OUT, *(f"{PROCESSED}/{name}" for name in TABLES), FIGURES_DIR),
        code=("pipeline.classify", "pipeline.segment", "pipeline.road", "pipeline.figures", "pipeline.schema"),
        description="7-class trajectory classification, dominant class and consistency, haptic-session reclassification",
    )
