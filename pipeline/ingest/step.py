"""The ingest stage's declaration: its command, inputs, outputs and params sections (pipeline.workflow.stages assembles the graph from these)."""

from __future__ import annotations

from pipeline.workflow.stages import Stage
from pipeline.workflow.paths import ADDED, RUNS, manifest_folder


def declare(params) -> Stage:
    manifest = params.experiment.manifest
    return Stage(
        "ingest", f"hsc ingest {manifest} --extra-manifests {ADDED} --out {RUNS}",
        deps=(manifest_folder(params), ADDED), params=("ingest", "road", "experiment", "design"), outs=(RUNS,), uncached=(RUNS,), code=("pipeline.ingest", "pipeline.schema", "pipeline.road", "pipeline.experiment"),
        description="validate raw logs and convert them to canonical Parquet runs",
    )
