"""The objective stage's declaration: its command, inputs, outputs and params sections (pipeline.workflow.stages assembles the graph from these)."""

from __future__ import annotations

from pipeline.workflow.stages import Stage
from pipeline.workflow.paths import FIGURES, PROCESSED, RUNS, TABLES

OUTPUT_TABLES = ("objective_anova.csv", "objective_normality.csv", "objective_anova_thesis.csv",
                 "objective_anova_thesis.md", "conflict_definitions.csv", "objective_pairwise.csv",
                 "objective_emmeans.csv", "objective_descriptives.csv", "objective_gain_change.csv",
                 # the former name of objective_gain_change.csv (its old columns), written for one release
                 "objective_ff_change.csv")
#: Tables written only with the gain role (design.roles.gain).
GAIN_TABLES = ("objective_gain_change.csv", "objective_ff_change.csv")
FIGURES_DIR = f"{FIGURES}/objective"


def declare(params) -> Stage:
    deps = [f"{PROCESSED}/condition_metrics.csv", f"{PROCESSED}/curve_conflict_definitions.parquet", RUNS]
    if params.design.sessions.manual is not None:
        deps.insert(2, f"{PROCESSED}/driver_labels.csv")
    # the gain change needs the gain role: without it the stage writes neither table
    tables = [name for name in OUTPUT_TABLES if name not in GAIN_TABLES or params.design.roles.gain is not None]
    outs = (*(f"{TABLES}/{name}" for name in tables), FIGURES_DIR)
    return Stage(
        "objective", "hsc objective", deps=tuple(deps),
        params=("objective", "stats", "metrics", "segment", "road", "ingest", "design", "figures"), outs=outs,
        code=("pipeline.objective", "pipeline.stats", "pipeline.figures"),
        description="mixed ANOVAs of the objective measures; comparison of conflict definitions; figures",
    )
