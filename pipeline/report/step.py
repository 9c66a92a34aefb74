"""The report stage's declaration: its command, inputs, outputs and params sections (pipeline.workflow.stages assembles the graph from these)."""

from __future__ import annotations

from pipeline.report.metrics import CONDITION_PLOT, METRICS_FILE, SIMULATION_PLOT
from pipeline.workflow.stages import Stage
from pipeline.workflow.paths import FIGURES, PROCESSED, REPORTS, RUNS, TABLES


def declare(params) -> Stage:
    """The report shows every parameter, so it reads every section."""
    deps = [TABLES, FIGURES, f"{RUNS}/index.csv"]
    if params.design.sessions.manual is not None:
        deps += [f"{PROCESSED}/driver_labels.csv", f"{PROCESSED}/driver_classes.csv"]
    # headline numbers and main curves (bar_horizontal: x is the value, y the category) for `dvc metrics diff` / `dvc plots diff` (pipeline.report.metrics)
    plots = [(CONDITION_PLOT, {"x": "conflict_time_pct", "y": "condition", "template": "bar_horizontal",
                               "title": "Conflict time per group x condition (mean of the condition table)"})]
    if params.sim.enabled:
        plots.append((SIMULATION_PLOT, {"x": "conflict_time_pct", "y": "scenario", "template": "bar_horizontal",
                                        "title": "Simulation grid: conflict time per scenario"}))
    return Stage(
        "report", f"hsc report --out {REPORTS}/index.html", deps=tuple(deps),
        params=tuple(params.section_names()), outs=(f"{REPORTS}/index.html",),
        code=("pipeline.report", "pipeline.sensitivity"),
        metrics=(METRICS_FILE,), plots=tuple(plots),
        description="self-contained HTML report",
    )
