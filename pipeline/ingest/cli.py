"""``hsc ingest``: raw logs of a manifest -> canonical Parquet runs + index.csv."""

from __future__ import annotations

def register(subparsers) -> None:
    p = subparsers.add_parser(
        "ingest",
        help="validate raw simulator logs and convert them to canonical Parquet runs",
        description="Read every run of RUNS.csv (CSV, Parquet or MATLAB logs), check and convert it "
        "to the canonical channels and units, and write one Parquet per run plus index.csv. "
        "Runs that fail are listed with what to do; the others are still written.",
    )
    p.add_argument("runs", nargs="?", default=None, metavar="RUNS.csv", help="run manifest (default: experiment.manifest)")
    p.add_argument("--participants", default=None, help="participant table (default: participants.csv beside RUNS.csv)")
    p.add_argument("--out", default=None, help="output folder (default: ingest.out_dir)")
    p.add_argument("--extra-manifests", default=None, metavar="DIR",
                   help="also ingest DIR/*/runs.csv (participants added with `hsc add-participant`)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(handler=handle)


def handle(args, params) -> int:
    from pipeline.ingest.stage import run

    return run(params, paths(args), progress=not args.no_progress)


def paths(args):
    """The stage's :class:`~pipeline.ingest.stage.Paths` from the parsed options."""
    from pipeline.ingest.stage import Paths

    return Paths(runs=args.runs, participants=args.participants, out=args.out, extra_manifests=args.extra_manifests)
