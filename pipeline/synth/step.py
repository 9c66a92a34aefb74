"""The synth stage's declaration: its command, inputs, outputs and params sections (pipeline.workflow.stages assembles the graph from these)."""

from __future__ import annotations

from pipeline.workflow.stages import Stage

OUT_DIR_PARAM = "synth.out_dir"


def declare(params) -> Stage | None:
    """Only the demo (``experiment.source: synthetic``) generates its logs."""
    if params.experiment.source != "synthetic":
        return None
    out = params.synth.out_dir
    return Stage(
        "synth", f"hsc synth --out {out}", deps=(),
        params=("synth", "design", "sim", "road", "segment", "classify", "hcr"), outs=(out,), uncached=(out,),
        code=("pipeline.synth", "pipeline.sim", "pipeline.classify", "pipeline.hcr", "pipeline.road", "pipeline.segment",
              "pipeline.schema"),
        description="generate the labelled SYNTHETIC demo experiment (raw logs + manifest)",
    )
