"""``hsc objective``: the 16 mixed ANOVAs of the objective measures, the conflict-definition comparison, figures."""

from __future__ import annotations

import sys
from pathlib import Path

DEFAULTS = {
    "conditions": "data/processed/condition_metrics.csv",
    "conflicts": "data/processed/curve_conflict_definitions.parquet",
    "labels": "data/processed/driver_labels.csv",
    "runs": "data/processed/runs",
    "tables": "reports/tables",
    "figures": "reports/figures/objective",
}


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "objective",
        help="mixed ANOVAs of driver torque, conflict time/torque and feedback torque; figures",
        description="Per objective measure, direction and phase: a mixed ANOVA (within the factors of "
        "design.within, between driver group) of condition_metrics.csv, the per-cell normality, the table in "
        "the thesis's layout, pairwise comparisons, descriptives, the gain change (design.roles.gain), the "
        "ranking of conditions under every conflict definition, and the figures.",
    )
    for key, default in DEFAULTS.items():
        p.add_argument(f"--{key}", default=default, help=f"default: {default}")
    p.add_argument("--no-figures", action="store_true", help="tables only")
    p.add_argument("--recompute", action="store_true", help="recompute every table and redraw every figure (default: keep those whose data are unchanged)")
    p.set_defaults(handler=handle)


def handle(args, params) -> int:
    import pandas as pd

    from pipeline.objective.tables import left_out, read_conditions, run_figures, run_tables
    from pipeline.road.geometry import road_from_config

    conditions = read_conditions(args.conditions)
    conflicts = pd.read_parquet(args.conflicts) if Path(args.conflicts).exists() else None
    if conflicts is None:
        print(f"hsc objective: {args.conflicts} not found; conflict definitions not compared", file=sys.stderr)
    written = run_tables(conditions, params.objective, params.stats, args.tables, args.conditions, conflicts,
                         params.metrics.aggregate, force=args.recompute, design=params.design)
    for why in left_out(params.design).values():
        print(f"hsc objective: {why}", file=sys.stderr)
    n = len(params.objective.measures) * 4
    print(f"hsc objective: {n} ANOVAs and their pairwise comparisons -> " + ", ".join(str(p) for p in written.values()), file=sys.stderr)
    if not args.no_figures:
        from pipeline.objective.posthoc import figure_pairwise, figure_specs

        pairwise = pd.read_csv(written["pairwise"]) if "pairwise" in written else None
        figs = run_figures(conditions, params.objective, args.figures, runs_dir=args.runs, labels_path=args.labels,
                           metrics_cfg=params.metrics, segment_cfg=params.segment, road=road_from_config(params.road, params.ingest.frame),
                           force=args.recompute, design=params.design, figures_cfg=params.figures,
                           pairwise=figure_pairwise(pairwise, figure_specs(params.objective, params.design)))
        print(f"hsc objective: {len(figs)} figure files -> {args.figures}", file=sys.stderr)
    return 0
