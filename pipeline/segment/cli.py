"""``hsc segment``: the per-curve table of all canonical runs."""

from __future__ import annotations

from pipeline.cli import add_runs_option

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
    from pipeline.segment.stage import run

    return run(params, paths(args), recompute=args.recompute)


def paths(args):
    """The stage's :class:`~pipeline.segment.stage.Paths` from the parsed options."""
    from pipeline.segment.stage import Paths

    return Paths(runs=args.runs, out=args.out)
