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
    import time

    from pipeline.synth.generate import generate_experiment

    out = args.out or params.synth.out_dir
    t0 = time.perf_counter()
    runs = generate_experiment(params, out, scale=args.scale, seed=args.seed, workers=args.workers)
    dt = time.perf_counter() - t0
    print(f"hsc synth: wrote {len(runs)} SYNTHETIC runs ({runs.attrs['n_samples']:,} samples, "
          f"{runs['participant'].nunique()} participants) to {out} in {dt:.1f} s")
    for w in runs.attrs["warnings"]:
        print(f"hsc synth: warning: {w}")
    return 0
