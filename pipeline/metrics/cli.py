"""``hsc metrics``: torque, conflict and driving metrics per curve and phase, and their aggregation."""

from __future__ import annotations

import sys

from pipeline.cli import add_runs_option, runs_folder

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
    import pandas as pd

    from pipeline.metrics.conflict import get_definition
    from pipeline.metrics.tables import run_metrics

    definition = args.definition or params.metrics.conflict_definition
    get_definition(definition)
    written = run_metrics(runs_folder(args, params), args.out, params.metrics, params.segment, params.road, definition,
                          args.conditions_out, args.workers, reuse=not args.recompute, frame=params.ingest.frame)
    table = pd.read_parquet(written["curve_metrics"], columns=["run_id"])
    print(f"hsc metrics: {len(table)} curve-phase rows from {table['run_id'].nunique()} runs "
          f"(conflict definition {definition}) -> " + ", ".join(str(p) for p in written.values()), file=sys.stderr)
    if "condition_metrics" not in written:
        print("hsc metrics: no measured day-2 haptic curves; condition table not written", file=sys.stderr)
    return 0
