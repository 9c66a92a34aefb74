"""Benchmark: `hsc metrics` on N canonical runs against a plain read of the same Parquet files.

Uses data/processed/runs if it holds runs, otherwise generates N runs of 18,000 samples
(180 s at 100 Hz on the default road) into a temporary folder. Prints both times and their
ratio (target: metrics within 2x of the plain read).

    python benchmarks/bench_metrics.py [--n 100] [--workers 0] [--runs DIR] [--repeat 9]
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

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from pipeline.config import load_params  # noqa: E402
from pipeline.metrics.tables import compute_metrics, list_runs  # noqa: E402
from pipeline.road.geometry import default_road, road_from_config  # noqa: E402
from pipeline.schema import RunMeta, read_run, write_run  # noqa: E402


def generate(folder: Path, n_runs: int, n_samples: int = 18_000, fs_hz: float = 100.0, v_mps: float = 22.22) -> list[Path]:
    road = default_road()
    rng = np.random.default_rng(0)
    t = np.arange(n_samples) / fs_hz
    station = v_mps * t
    kappa = road.curvature(station)
    paths = []
    hcrs = ["R4L4", "R3L5", "R2L1", "Personalised"]
    for i in range(n_runs):
        lateral = 0.4 * np.sin(2 * np.pi * 0.05 * t + i) + 0.02 * rng.standard_normal(n_samples).cumsum() / 50
        steer = 16 * 2.6 * kappa + np.radians(2) * np.sin(2 * np.pi * 0.3 * t + i)
        ff = 2.0 * kappa / kappa.__abs__().max()
        fb = 0.3 * np.sin(2 * np.pi * 0.2 * t + i)
        df = pd.DataFrame({"t": t, "station": station, "lateral": lateral, "curvature": kappa, "steer": steer,
                           "torque_driver": ff * 0.5 - fb + 0.1 * rng.standard_normal(n_samples),
                           "torque_hsc": ff + fb, "torque_ff": ff, "torque_fb": fb})
        meta = RunMeta(participant=str(i // 8 + 1), day=2, trial=1, hcr=hcrs[i % 4], ff=[0.5, 0.92][(i // 4) % 2],
                       group="R3L5" if i % 16 < 8 else "curve_cutters", synthetic=True)
        paths.append(write_run(df, meta, folder / f"{meta.run_id}.parquet"))
    return paths


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=100, help="runs to generate when no dataset is present")
    ap.add_argument("--workers", type=int, default=0, help="metrics worker processes (0 = cores)")
    ap.add_argument("--runs", default=str(ROOT / "data/processed/runs"))
    ap.add_argument("--repeat", type=int, default=9, help="rounds of the three timings (the median round is reported)")
    args = ap.parse_args()
    params = load_params(ROOT / "params.yaml")
    runs_dir = Path(args.runs)
    tmp = None
    if runs_dir.is_dir() and any(runs_dir.glob("*.parquet")):
        files = list_runs(runs_dir)
        source = f"{len(files)} runs of {runs_dir}"
        road = road_from_config(params.road)
    else:
        tmp = tempfile.TemporaryDirectory()
        files = generate(Path(tmp.name), args.n)
        source = f"{len(files)} generated runs of 18,000 samples"
        road = default_road()
    workers = args.workers or os.cpu_count() or 1

    # warm the page cache and the imports, so neither timing pays for them
    for f in files[:4]:
        read_run(f)
    compute_metrics(files[:2], params.metrics, params.segment, road, params.road.lane_width_m, params.road.car_width_m, workers=1)

    # two baselines: pyarrow's own read of each whole file (every channel, to Arrow), as the
    # ingest benchmark; and the pipeline's read_run (every channel to a float64 DataFrame).
    # The three are measured in turn, --repeat times: this machine's speed drifts by a third
    # within a minute, so a ratio is taken within each round and the median round reported.
    rounds = []
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        n_samples = sum(pq.read_table(f).num_rows for f in files)
        t_read = time.perf_counter() - t0
        t0 = time.perf_counter()
        for f in files:
            read_run(f)
        t_read_run = time.perf_counter() - t0
        t0 = time.perf_counter()
        table, conflicts = compute_metrics(files, params.metrics, params.segment, road, params.road.lane_width_m,
                                           params.road.car_width_m, workers=workers)
        t_metrics = time.perf_counter() - t0
        rounds.append((t_metrics / t_read, t_read, t_metrics, t_read_run))
    rounds.sort()
    ratio, t_read, t_metrics, t_read_run = rounds[len(rounds) // 2]

    print(f"bench_metrics: {source}, {n_samples:,} samples, {len(table):,} curve-phase rows "
          f"(+ {len(conflicts):,} conflict rows for all definitions), {workers} worker(s); median of {len(rounds)} rounds")
    print(f"  plain read (pq.read_table of every file, 1 process):  {t_read:7.3f} s")
    print(f"  hsc metrics (read + segment + all metrics): {t_metrics:7.3f} s")
    print(f"  read_run of every file, 1 process:   {t_read_run:7.3f} s")
    print(f"  ratio metrics / pq.read_table: {ratio:.2f} (rounds: {', '.join(f'{r[0]:.2f}' for r in rounds)}); "
          f"metrics / read_run: {t_metrics / t_read_run:.2f} (target <= 2)")
    if tmp is not None:
        tmp.cleanup()
    return 0


if __name__ == "__main__":
    sys.exit(main())
