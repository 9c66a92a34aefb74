"""``hsc synth``: generate the labelled SYNTHETIC demo experiment (raw logs + manifests)."""

from __future__ import annotations

import argparse


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "synth",
        help="generate a SYNTHETIC demo dataset of raw simulator logs (labelled synthetic)",
        description="Simulate a synthetic thesis-scale experiment (day 1 manual, day 2 with haptic shared control) "
                    "with a preview driver model and write canonical logs, runs.csv and participants.csv. "
                    "The data are SYNTHETIC: file names, the manifest and every run's metadata say so.",
    )
    p.add_argument("--out", default=None, help="output folder (default: synth.out_dir, data/raw/synthetic)")
    p.add_argument("--seed", type=int, default=None, help="random seed (default: synth.seed)")
    p.add_argument("--scale", default=None, help="size: full (85 + 32 drivers, 12 curves) or small (for tests); default synth.scale")
    p.add_argument("--workers", type=int, default=None, help="parallel processes (default: synth.workers)")
    p.set_defaults(handler=handle)


def handle(args: argparse.Namespace, params) -> int:
    from pipeline.synth.stage import run

    return run(params, paths(args), seed=args.seed, scale=args.scale, workers=args.workers)


def paths(args: argparse.Namespace):
    """The stage's :class:`~pipeline.synth.stage.Paths` from the parsed options."""
    from pipeline.synth.stage import Paths

    return Paths(out=args.out)
