"""The hcr stage's declaration: its command, inputs, outputs and params sections (pipeline.workflow.stages assembles the graph from these)."""

from __future__ import annotations

from pipeline.workflow.stages import Stage
from pipeline.workflow.paths import FIGURES, PROCESSED, RUNS, TABLES

OUT_DIR = f"{PROCESSED}/hcr"
FIGURES_DIR = f"{FIGURES}/hcr"
OPTIMALITY = f"{TABLES}/hcr_optimality.csv"


def declare(params) -> Stage | None:
    """Reference trajectories are built from the manual session. Without a reference role
    (``design.roles.reference``) the stage writes only its notes (``OUT_DIR/notes.txt``: why
    nothing was built), so the optimality table and the figures are no outputs of it."""
    if params.design.sessions.manual is None:
        return None
    outs = (OUT_DIR, FIGURES_DIR, OPTIMALITY) if params.design.reference_factor is not None else (OUT_DIR,)
    return Stage(
        "hcr", f"hsc hcr --curves {PROCESSED}/curves.csv --runs {RUNS} --out-dir {OUT_DIR} --figures-dir {FIGURES_DIR} "
        f"--optimality {OPTIMALITY}",
        deps=(RUNS, f"{PROCESSED}/curves.csv", f"{PROCESSED}/driver_classes.csv"),
        params=("hcr", "segment", "road", "ingest", "sim", "classify", "design", "metrics", "figures"),
        outs=outs, uncached=(OUT_DIR,),
        code=("pipeline.hcr", "pipeline.sim", "pipeline.figures", "pipeline.schema"),
        description="class-average, personalised and centreline reference trajectories; their minimum TLC and maximum lateral acceleration",
    )
