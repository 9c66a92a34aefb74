"""Whole-pipeline timings on the thesis-scale synthetic dataset, in a fresh copy of the project.

Prints, all measured in this one run:
* `hsc synth` (generation, excluded from the pipeline target);
* `dvc repro` from raw logs to report, per stage (target: < 3 min on 2 cores);
* a no-op `dvc repro` (target: < 10 s);
* adding one participant (`hsc add-participant` + `dvc repro`, target: < 20 s);
* the same run through `hsc run` (no DVC) for comparison.

    python benchmarks/bench_pipeline.py [--scale full|small] [--keep DIR]
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pandas as pd
import yaml

ROOT = Path(__file__).resolve().parents[1]


def run(cmd: list[str], cwd: Path) -> tuple[float, str]:
    env = {**os.environ, "HSC_PROGRESS": "0", "PATH": str(Path(sys.executable).parent) + os.pathsep + os.environ["PATH"]}
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, env=env)
    dt = time.perf_counter() - t0
    if proc.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed:\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}")
    return dt, proc.stdout + proc.stderr


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--scale", default="full")
    ap.add_argument("--keep", default=None, help="project copy folder to keep (default: a temp folder, removed)")
    args = ap.parse_args()
    proj = Path(args.keep) if args.keep else Path(tempfile.mkdtemp(prefix="hsc_bench_"))
    proj.mkdir(parents=True, exist_ok=True)
    shutil.copytree(ROOT / "pipeline", proj / "pipeline", ignore=shutil.ignore_patterns("__pycache__"), dirs_exist_ok=True)
    shutil.copy(ROOT / "dvc.yaml", proj)
    shutil.copy(ROOT / "report_template.html.j2", proj)  # the demo's report template (report.template)
    (proj / "data/raw/added").mkdir(parents=True, exist_ok=True)
    shutil.copy(ROOT / "data/raw/questionnaires.csv", proj / "data/raw/")
    params = yaml.safe_load((ROOT / "params.yaml").read_text())
    params["synth"]["scale"] = args.scale
    if params["synth"]["scales"][args.scale].get("directions"):
        params["road"]["directions"] = params["synth"]["scales"][args.scale]["directions"]
    (proj / "params.yaml").write_text(yaml.safe_dump(params, sort_keys=False))
    run(["git", "init", "-q"], proj)
    run(["dvc", "init", "-q"], proj)
    run(["dvc", "config", "core.analytics", "false"], proj)

    t_synth, _ = run(["dvc", "repro", "synth"], proj)
    runs = pd.read_csv(proj / "data/raw/synthetic/runs.csv", dtype=str, keep_default_na=False)
    n_samples = sum(pd.read_parquet(proj / "data/raw/synthetic" / f, columns=["t"]).shape[0] for f in runs["file"])
    print(f"synthetic dataset: {runs.participant.nunique()} participants, {len(runs)} runs, {n_samples / 1e6:.1f} M samples")
    print(f"hsc synth (dvc repro synth):            {t_synth:7.1f} s")

    t_full, log = run(["dvc", "repro"], proj)
    print(f"dvc repro, raw logs -> report:          {t_full:7.1f} s   (incl. the sensitivity stage; target <= 45 s without it)")
    t_noop, log2 = run(["dvc", "repro"], proj)
    # only the always-run `code` stage runs (it re-records unchanged code stamps)
    assert re.findall(r"Running stage '([^']+)'", log2) == ["code"], log2
    print(f"dvc repro, nothing changed:             {t_noop:7.1f} s   (target < 10 s)")

    mine = runs[(runs.participant == runs.participant.iloc[0]) & (runs.day == "1")]
    incoming = proj / "incoming"
    incoming.mkdir(exist_ok=True)
    for f in mine["file"]:
        shutil.copy(proj / "data/raw/synthetic" / f, incoming / Path(f).name)
    mine.assign(file=[Path(f).name for f in mine["file"]]).drop(columns=["participant"]).to_csv(incoming / "runs.csv", index=False)
    t_add1, _ = run(["hsc", "add-participant", "--id", "9001", "--group", "R3L5", "--logs", str(incoming), "--no-run"], proj)
    t_add2, log3 = run(["dvc", "repro"], proj)
    ran = re.findall(r"Running stage '([^']+)'", log3)
    print(f"add one participant (validate + repro): {t_add1 + t_add2:7.1f} s   (target <= 8 s); stages re-run: {', '.join(ran)}")

    shutil.rmtree(proj / ".hsc", ignore_errors=True)
    t_run, log4 = run(["hsc", "run", "--force", "ingest", "segment", "classify", "hcr", "metrics", "objective", "subjective", "simulate", "report"], proj)
    print(f"hsc run --force (no DVC, per-run caches warm): {t_run:7.1f} s")
    for line in log4.splitlines():
        if line.startswith("[") and "done in" in line:
            print("   ", line)
    if not args.keep:
        shutil.rmtree(proj)


if __name__ == "__main__":
    main()
