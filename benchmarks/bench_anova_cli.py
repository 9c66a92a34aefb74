"""Benchmark: `hsc anova` on a 200-row CSV, whole command against its computation, in one run.

Writes a 200-row long-format CSV (25 subjects in 2 unequal groups x HCR (4) x FF (2)), then
measures, each as the median of --repeat runs:

* the whole command (`python -m pipeline.cli anova ... --pairwise hcr --pairwise 'hcr|ff'`,
  a fresh interpreter as a user's shell starts it; target <= 1.2 s, issue 15);
* the bare interpreter start (`python -c pass`) and the start-up up to the command's handler
  (`python -c "import pipeline.cli, pipeline.config"`: argparse + params loading);
* the computation in process (mixed_anova + posthoc on the same table).

    python benchmarks/bench_anova_cli.py [--repeat 5]
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from pipeline.stats.anova import mixed_anova  # noqa: E402
from pipeline.stats.posthoc import posthoc  # noqa: E402


def table_200_rows() -> pd.DataFrame:
    rng = np.random.default_rng(15)
    rows = []
    for subject in range(25):
        group = "R3L5" if subject < 14 else "curve_cutters"
        offset = rng.normal(0, 1)
        for h, hcr in enumerate(["R4L4", "R3L5", "R2L1", "Personalised"]):
            for f, ff in enumerate([0.5, 0.92]):
                rows.append(dict(participant=subject + 1, group=group, hcr=hcr, ff=ff,
                                 driver_torque_nm=2 + offset + 0.3 * h - 0.4 * f + rng.normal(0, 0.5)))
    return pd.DataFrame(rows)


def median_seconds(command: list[str], repeat: int, env: dict) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        subprocess.run(command, check=True, cwd=ROOT, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    with tempfile.TemporaryDirectory() as tmp:
        data = table_200_rows()
        source = Path(tmp) / "conditions.csv"
        data.to_csv(source, index=False)
        command = [sys.executable, "-m", "pipeline.cli", "anova", str(source), "--dv", "driver_torque_nm",
                   "--subject", "participant", "--within", "hcr,ff", "--between", "group",
                   "--pairwise", "hcr", "--pairwise", "hcr|ff", "--out", str(Path(tmp) / "anova.csv")]
        whole = median_seconds(command, args.repeat, env)
        bare = median_seconds([sys.executable, "-c", "pass"], args.repeat, env)
        startup = median_seconds([sys.executable, "-c", "import pipeline.cli, pipeline.config as c; "
                                  "c.load_params('params.yaml')"], args.repeat, env)
        compute = []
        for _ in range(args.repeat):
            start = time.perf_counter()
            mixed_anova(data, "driver_torque_nm", "participant", ["hcr", "ff"], "group")
            posthoc(data, "driver_torque_nm", "participant", ["hcr", "ff"], "group", ["hcr", "hcr|ff"])
            compute.append(time.perf_counter() - start)
    print(f"hsc anova, 200 rows, --pairwise hcr, hcr|ff (median of {args.repeat}):")
    print(f"  whole command            {whole:6.3f} s   (target <= 1.2 s)")
    print(f"  python -c pass           {bare:6.3f} s")
    print(f"  start-up + params load   {startup:6.3f} s")
    print(f"  computation in process   {statistics.median(compute):6.3f} s")
    return 0 if whole <= 1.2 else 1


if __name__ == "__main__":
    raise SystemExit(main())
