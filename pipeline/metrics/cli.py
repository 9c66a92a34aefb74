"""``hsc metrics``: torque, conflict and driving metrics per curve and phase, and their aggregation."""

from __future__ import annotations

from pipeline.cli import add_runs_option

DEFAULT_OUT = "data/processed/curve_metrics.parquet"


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "metrics",
        help="per-curve/phase torques, conflict and driving metrics; per-condition aggregation",
        description="Compute the metrics of every curve and phase of every canonical run of --runs "
        "(curve table, Parquet), the conflict metrics under every conflict definition "
        "(curve_conflict_definitions.parquet beside it) and their aggregation per participant x "
        "condition x direction x phase over the measured day-2 curves (condition_metrics.csv beside it).",
    )
    add_runs_option(p)
    p.add_argument("--out", default=DEFAULT_OUT, help=f"curve table (Parquet, default: {DEFAULT_OUT})")
    p.add_argument("--definition", default=None, help="conflict definition (default: metrics.conflict_definition)")
    p.add_argument("--conditions-out", default=None, help="condition table (CSV, default: condition_metrics.csv beside --out)")
    p.add_argument("--workers", type=int, default=None, help="parallel processes (default: metrics.workers)")
    p.add_argument("--recompute", action="store_true",
                   help="recompute every run (default: reuse the rows of runs whose content and parameters are unchanged)")
    p.set_defaults(handler=handle)


def handle(args, params) -> int:
    from pipeline.metrics.stage import run

    return run(params, paths(args), definition=args.definition, workers=args.workers, recompute=args.recompute)


def paths(args):
    """The stage's :class:`~pipeline.metrics.stage.Paths` from the parsed options."""
    from pipeline.metrics.stage import Paths

    return Paths(runs=args.runs, out=args.out, conditions_out=args.conditions_out)
