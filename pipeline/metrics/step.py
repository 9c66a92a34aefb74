"""The metrics stage's declaration: its command, inputs, outputs and params sections (pipeline.workflow.stages assembles the graph from these)."""

from __future__ import annotations

from pipeline.workflow.stages import Stage
from pipeline.workflow.paths import PROCESSED, RUNS

OUT = f"{PROCESSED}/curve_metrics.parquet"
CONFLICTS = f"{PROCESSED}/curve_conflict_definitions.parquet"
CONDITIONS = f"{PROCESSED}/condition_metrics.csv"


def declare(params) -> Stage:
    return Stage(
        "metrics", f"hsc metrics --runs {RUNS} --out {OUT}",
        deps=(RUNS,), params=("metrics", "segment", "road", "ingest", "design"), outs=(OUT, CONFLICTS, CONDITIONS),
        code=("pipeline.metrics", "pipeline.segment", "pipeline.road", "pipeline.schema"),
        description="torques, conflicts and driving metrics per curve and phase; per-condition aggregates",
    )
