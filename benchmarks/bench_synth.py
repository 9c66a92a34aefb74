"""Timing of `hsc synth`: the whole synthetic experiment, and one run's simulation.

Usage: python benchmarks/bench_synth.py [--scale full|small] [--workers N] [--out DIR]
Prints the simulation time of one run, then the wall time, runs and samples of the whole
generation (simulation, Parquet writing, day-1 classification and HCR building included).
"""

from __future__ import annotations

import argparse
import tempfile
import time


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--scale", default="full")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default=None, help="output folder (default: a temporary folder)")
    args = ap.parse_args()

    from pipeline.config import load_params
    from pipeline.road.geometry import default_road
    from pipeline.synth.driver import class_driver
    from pipeline.synth.generate import generate_experiment
    from pipeline.synth.run_log import Loop, simulate_run

    params = load_params()
    road = default_road()
    loop = Loop(params.sim)
    t0 = time.perf_counter()
    for seed in range(5):
        df = simulate_run(road, class_driver(3, 5), loop, seed=seed)
    one = (time.perf_counter() - t0) / 5
    print(f"one manual run ({len(df):,} samples, 12 curves): {one * 1e3:.0f} ms simulation, 1 process")

    with tempfile.TemporaryDirectory() as tmp:
        out = args.out or tmp
        t0 = time.perf_counter()
        runs = generate_experiment(params, out, scale=args.scale, workers=args.workers)
        dt = time.perf_counter() - t0
    n = runs.attrs["n_samples"]
    print(f"hsc synth --scale {args.scale} ({args.workers} workers): {dt:.1f} s wall, {len(runs)} runs, "
          f"{n:,} samples ({n / dt / 1e6:.2f} M samples/s), {runs['participant'].nunique()} participants, "
          f"{runs[runs['day'] == 2]['participant'].nunique()} on day 2")


if __name__ == "__main__":
    main()
