"""``hsc ingest``: raw logs of a manifest -> canonical Parquet runs + index.csv."""

from __future__ import annotations

import sys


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
    from pipeline.ingest.canonical import find_manifests, ingest_manifest

    manifests = [args.runs or params.experiment.manifest]
    if args.extra_manifests:
        manifests += find_manifests(args.extra_manifests)
    summary = ingest_manifest(
        manifests,
        args.participants,
        args.out or params.ingest.out_dir,
        params.ingest,
        params.road,
        progress=not args.no_progress,
        design=params.design,
    )
    print(summary.text(), file=sys.stdout if summary.ok else sys.stderr)
    return 0 if summary.ok else 1
