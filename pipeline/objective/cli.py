"""``hsc objective``: the 16 mixed ANOVAs of the objective measures, the conflict-definition comparison, figures."""

from __future__ import annotations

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
    from pipeline.objective.stage import run

    return run(params, paths(args), figures=not args.no_figures, recompute=args.recompute)


def paths(args):
    """The stage's :class:`~pipeline.objective.stage.Paths` from the parsed options."""
    from pipeline.objective.stage import Paths

    return Paths(**{key: getattr(args, key) for key in DEFAULTS})
