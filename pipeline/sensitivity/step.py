"""The sensitivity stage's declaration: its command, inputs, outputs and params sections (pipeline.workflow.stages assembles the graph from these)."""

from __future__ import annotations

from pipeline.workflow.paths import FIGURES, PROCESSED, RUNS, TABLES
from pipeline.workflow.stages import Stage

OUT = f"{TABLES}/sensitivity.csv"
FIGURES_DIR = f"{FIGURES}/sensitivity"


def declare(params) -> Stage | None:
    """Optional (``sensitivity.enabled``); it reads the classify and metrics stages' per-run tables as caches."""
    if not params.sensitivity.enabled:
        return None
    deps = [RUNS, f"{PROCESSED}/curve_metrics.parquet", f"{PROCESSED}/curve_conflict_definitions.parquet"]
    if params.design.sessions.manual is not None:
        deps.insert(1, f"{PROCESSED}/curves.csv")
    return Stage(
        "sensitivity", f"hsc sensitivity --runs {RUNS} --out {OUT} --figures-dir {FIGURES_DIR}", deps=tuple(deps),
        params=("sensitivity", "classify", "segment", "metrics", "road", "ingest", "design", "stats", "figures"),
        outs=(OUT, FIGURES_DIR),
        code=("pipeline.sensitivity", "pipeline.classify", "pipeline.metrics", "pipeline.segment", "pipeline.road", "pipeline.objective",
              "pipeline.stats", "pipeline.figures", "pipeline.schema"),
        description="headline quantities recomputed under each alternative analysis reading, one at a time",
    )
