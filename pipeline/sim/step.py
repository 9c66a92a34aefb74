"""The sim stage's declaration: its command, inputs, outputs and params sections (pipeline.workflow.stages assembles the graph from these)."""

from __future__ import annotations

from pipeline.workflow.stages import Stage
from pipeline.workflow.paths import FIGURES, REPORTS, TABLES


def declare(params) -> Stage | None:
    """The offline simulation is optional (``sim.enabled``)."""
    if not params.sim.enabled:
        return None
    return Stage(
        "simulate", f"hsc simulate --out-dir {REPORTS}", deps=(), params=("sim", "figures"),
        outs=(f"{TABLES}/simulation_conflicts.csv", f"{FIGURES}/simulation"),
        code=("pipeline.sim", "pipeline.metrics.conflict", "pipeline.figures"),
        description="the thesis's 18-scenario offline simulation grid",
    )
