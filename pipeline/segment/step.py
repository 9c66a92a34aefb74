"""The segment stage's declaration: its command, inputs, outputs and params sections (pipeline.workflow.stages assembles the graph from these)."""

from __future__ import annotations

from pipeline.workflow.stages import Stage
from pipeline.workflow.paths import PROCESSED, RUNS

OUT = f"{PROCESSED}/segments.csv"


def declare(params) -> Stage:
    return Stage(
        "segment", f"hsc segment --runs {RUNS} --out {OUT}",
        deps=(RUNS,), params=("segment", "road", "ingest"), outs=(OUT,),
        code=("pipeline.segment", "pipeline.road", "pipeline.schema"),
        description="cut every curve into prepositioning and curve phase",
    )
