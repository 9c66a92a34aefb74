"""``hsc segment``: the per-curve table of all canonical runs."""

from __future__ import annotations

import sys

from pipeline.cli import add_runs_option, runs_folder

DEFAULT_OUT = "data/processed/segments.csv"


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "segment",
        help="find each curve's start and its prepositioning / curve phase in every run",
        description="Segment every canonical run of --runs (default: ingest.out_dir) into curves "
        "and write one row per run and curve.",
    )
    add_runs_option(p)
    p.add_argument("--out", default=DEFAULT_OUT, help=f"per-curve table (CSV, default: {DEFAULT_OUT})")
    p.add_argument("--recompute", action="store_true",
                   help="segment every run (default: keep the rows of runs whose content and parameters are unchanged)")
    p.set_defaults(handler=handle)


def handle(args, params) -> int:
    from pipeline.road.geometry import road_from_config
    from pipeline.segment.curves import run_segment

    runs_dir = runs_folder(args, params)
    table = run_segment(runs_dir, args.out, params.segment, road_from_config(params.road, params.ingest.frame), reuse=not args.recompute)
    n_runs = table["run_id"].nunique() if len(table) else 0
    n_incomplete = int((~table["complete"].astype(bool)).sum()) if len(table) else 0
    print(f"hsc segment: {len(table)} curves from {n_runs} runs -> {args.out}"
          + (f" ({n_incomplete} incomplete)" if n_incomplete else ""), file=sys.stderr)
    return 0
