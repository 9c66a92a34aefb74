"""The report stage's declaration: its command, inputs, outputs and params sections (pipeline.workflow.stages assembles the graph from these)."""

from __future__ import annotations

from pipeline.workflow.stages import Stage
from pipeline.workflow.paths import FIGURES, PROCESSED, REPORTS, RUNS, TABLES


def declare(params) -> Stage:
    """The report shows every parameter, so it reads every section."""
    deps = [TABLES, FIGURES, f"{RUNS}/index.csv"]
    if params.design.sessions.manual is not None:
        deps += [f"{PROCESSED}/driver_labels.csv", f"{PROCESSED}/driver_classes.csv"]
    return Stage(
        "report", f"hsc report --out {REPORTS}/index.html", deps=tuple(deps),
        params=tuple(params.section_names()), outs=(f"{REPORTS}/index.html",),
        code=("pipeline.report", "pipeline.sensitivity"),
        description="self-contained HTML report",
    )
