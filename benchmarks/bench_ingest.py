"""Speed of `hsc ingest` against a plain pyarrow read + write of the same files, in one run.

Generates N runs of 18,000 samples (3 min at 100 Hz) as Parquet with lab-style column names
and units into a temporary folder, then times
  1. plain: pyarrow.parquet.read_table + write_table of every file (serial), and
  2. ingest: pipeline.ingest.ingest_manifest (validation, unit conversion, gap checks,
     canonical write; in ingest.workers processes).
Prints both times and their ratio (target, issue 15: ingest with workers=1 within 1.2x of
the serial plain read + write, both measured in this one run; pyarrow default options).

    python benchmarks/bench_ingest.py [--runs 100] [--workers 1] [--repeat 3]
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow.parquet as pq

from pipeline.ingest import ingest_manifest
from pipeline.ingest.config import Config
from pipeline.road.config import Config as RoadConfig

N_SAMPLES = 18_000
#: the road the 3-min logs drive through completely (ingest refuses a log that misses a curve)
DIRECTIONS = "LRRLRLLRLR"
LAB = {  # canonical channel -> (lab column, lab unit, SI -> lab factor)
    "t": ("Time_ms", "ms", 1e3), "station": ("Distance", "m", 1.0), "x": ("PosX", "m", 1.0), "y": ("PosY", "m", 1.0),
    "psi": ("Heading", "deg", 180 / np.pi), "lateral": ("LatOffset", "m", 1.0), "curvature": ("RoadCurvature", "1/m", 1.0),
    "steer": ("SteeringWheelAngle", "deg", 180 / np.pi), "torque_driver": ("DriverTorque", "Nm", 1.0),
    "torque_hsc": ("HSCTorque", "Nm", 1.0), "torque_ff": ("FFTorque", "Nm", 1.0), "torque_fb": ("FBTorque", "Nm", 1.0),
}


def make_runs(folder: Path, n_runs: int) -> Path:
    from pipeline.road.geometry import default_road

    road = default_road(DIRECTIONS)
    rng = np.random.default_rng(0)
    t = np.arange(N_SAMPLES) / 100.0
    station = 22.22 * t
    base = dict(t=t, station=station, curvature=road.curvature(station), psi=road.heading(station))
    for i in range(n_runs):
        lateral = 0.3 * np.sin(2 * np.pi * station / (500 + i))
        x, y = road.to_world(station, lateral)
        noise = rng.normal(0, 0.01, (5, N_SAMPLES))
        chans = dict(base, x=x, y=y, lateral=lateral, steer=42 * base["curvature"] + noise[0],
                     torque_driver=noise[1], torque_hsc=noise[2], torque_ff=noise[3], torque_fb=noise[4])
        pd.DataFrame({LAB[ch][0]: chans[ch] * LAB[ch][2] for ch in LAB}).to_parquet(folder / f"run{i:04d}.parquet", index=False)
    participants = pd.DataFrame(dict(participant=[str(p) for p in range(1, n_runs // 8 + 2)], group="R3L5"))
    participants.to_csv(folder / "participants.csv", index=False)
    runs = pd.DataFrame(dict(file=[f"run{i:04d}.parquet" for i in range(n_runs)],
                             participant=[str(i // 8 + 1) for i in range(n_runs)], day=2,
                             hcr=[["R4L4", "R3L5", "R2L1", "Personalised"][i % 4] for i in range(n_runs)],
                             ff=[[0.5, 0.92][(i // 4) % 2] for i in range(n_runs)], trial=1, training=0))
    runs.to_csv(folder / "runs.csv", index=False)
    return folder / "runs.csv"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=100)
    ap.add_argument("--workers", type=int, default=1, help="ingest.workers (1 = serial, as the target; 0 = cores)")
    ap.add_argument("--repeat", type=int, default=3, help="rounds of the two timings (the median round is reported)")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        (tmp / "raw").mkdir()
        t0 = time.perf_counter()
        runs_csv = make_runs(tmp / "raw", args.runs)
        print(f"generated {args.runs} runs x {N_SAMPLES} samples in {time.perf_counter() - t0:.1f} s", file=sys.stderr)
        files = sorted((tmp / "raw").glob("*.parquet"))

        cfg = Config(columns={ch: {"column": c, "unit": u} for ch, (c, u, _) in LAB.items()}, workers=args.workers)
        # the two are timed in turn, --repeat times (this machine's speed drifts by a third within
        # a minute): the ratio of each round, and the round of the median ratio reported
        rounds = []
        for k in range(args.repeat):
            (tmp / f"plain{k}").mkdir()
            t0 = time.perf_counter()
            for f in files:
                pq.write_table(pq.read_table(f), tmp / f"plain{k}" / f.name)
            plain_s = time.perf_counter() - t0
            # a fresh cache folder: the runs are ingested, not found in an earlier run's per-run cache
            os.environ["HSC_CACHE_DIR"] = str(tmp / f"cache{k}")
            t0 = time.perf_counter()
            summary = ingest_manifest(runs_csv, None, tmp / f"out{k}", cfg, RoadConfig(directions=DIRECTIONS), progress=False)
            ingest_s = time.perf_counter() - t0
            assert summary.ok, summary.text()
            rounds.append((ingest_s / plain_s, plain_s, ingest_s))
        rounds.sort()
        ratio, plain_s, ingest_s = rounds[len(rounds) // 2]
    workers = args.workers or os.cpu_count()
    print(f"runs: {args.runs} x {N_SAMPLES} samples, 12 channels; ingest workers: {workers}; median of {len(rounds)} rounds")
    print(f"plain pyarrow read+write (serial): {plain_s:.2f} s ({1e3 * plain_s / args.runs:.1f} ms/run)")
    print(f"hsc ingest (ingest_manifest):      {ingest_s:.2f} s ({1e3 * ingest_s / args.runs:.1f} ms/run)")
    target = " (target <= 1.2 with workers=1)" if args.workers == 1 else ""
    print(f"ratio ingest / plain: {ratio:.2f}{target} (rounds: {', '.join(f'{r[0]:.2f}' for r in rounds)})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
