"""Whole-pipeline timings on the thesis-scale synthetic dataset, in a fresh copy of the project.

Prints, all measured in this one run on the same machine (the sensitivity stage is switched
off in the copy's params.yaml: the speed targets exclude it, as they exclude synthesis):

* `hsc synth` (generation; excluded from the pipeline target);
* raw logs -> report with cold per-run caches, by `hsc run` (target <= 45 s) and by
  `dvc repro` (every stage a process, outputs hashed by DVC), each stage's time beside it;
* a no-op `dvc repro` (a no-op `hsc run` is bench_noop_run.py's);
* adding one participant (three day-1 logs): `hsc add-participant` (validate + re-run what
  changed, target <= 8 s) and `hsc add-participant --no-run` + `dvc repro`.

    python benchmarks/bench_pipeline.py [--scale full|small] [--keep DIR]
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import stat
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pandas as pd
import yaml

ROOT = Path(__file__).resolve().parents[1]
STAGE_TIME = re.compile(r"^\[(\w+)\] done in ([0-9.]+) s", re.M)


def run(cmd: list[str], cwd: Path, env: dict | None = None) -> tuple[float, str]:
    full_env = {**os.environ, "HSC_PROGRESS": "0", "PATH": str(Path(sys.executable).parent) + os.pathsep + os.environ["PATH"],
                **(env or {})}
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, env=full_env)
    dt = time.perf_counter() - t0
    if proc.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed:\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}")
    return dt, proc.stdout + proc.stderr


def stage_times(log: str) -> str:
    return ", ".join(f"{name} {float(t):.1f}" for name, t in STAGE_TIME.findall(log))


def timing_shim(folder: Path) -> Path:
    """An `hsc` first on PATH that appends each command's wall time to a log (DVC runs each
    stage as its own `hsc` process; DVC itself prints no durations)."""
    folder.mkdir(parents=True, exist_ok=True)
    real = shutil.which("hsc", path=str(Path(sys.executable).parent) + os.pathsep + os.environ["PATH"])
    log = folder / "times.log"
    shim = folder / "hsc"
    shim.write_text(f"""#!{sys.executable}
import subprocess, sys, time
t = time.perf_counter()
rc = subprocess.call([{real!r}, *sys.argv[1:]])
with open({str(log)!r}, "a") as f:
    f.write(f"{{sys.argv[1]}} {{time.perf_counter() - t:.2f}}\\n")
sys.exit(rc)
""")
    shim.chmod(shim.stat().st_mode | stat.S_IXUSR)
    return log


def remove_outputs(proj: Path) -> None:
    for rel in ("data/processed", "data/cache", "reports", ".hsc/lock.yaml", ".hsc/md5.json"):
        path = proj / rel
        if path.is_dir():
            shutil.rmtree(path)
        elif path.exists():
            path.unlink()


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--scale", default="full")
    ap.add_argument("--keep", default=None, help="project copy folder to keep (default: a temp folder, removed)")
    args = ap.parse_args()
    proj = Path(args.keep) if args.keep else Path(tempfile.mkdtemp(prefix="hsc_bench_"))
    proj.mkdir(parents=True, exist_ok=True)
    shutil.copy(ROOT / "report_template.html.j2", proj)  # the demo's report template (report.template)
    (proj / "data/raw/added").mkdir(parents=True, exist_ok=True)
    shutil.copy(ROOT / "data/raw/questionnaires.csv", proj / "data/raw/")
    params = yaml.safe_load((ROOT / "params.yaml").read_text())
    params["synth"]["scale"] = args.scale
    params["sensitivity"]["enabled"] = False
    if params["synth"]["scales"][args.scale].get("directions"):
        params["road"]["directions"] = params["synth"]["scales"][args.scale]["directions"]
    (proj / "params.yaml").write_text(yaml.safe_dump(params, sort_keys=False))
    run(["hsc", "dvc-yaml"], proj)
    run(["git", "init", "-q"], proj)
    run(["dvc", "init", "-q"], proj)
    run(["dvc", "config", "core.analytics", "false"], proj)
    times = timing_shim(proj.parent / f"{proj.name}_shim")
    shim_env = {"PATH": str(times.parent) + os.pathsep + str(Path(sys.executable).parent) + os.pathsep + os.environ["PATH"]}

    t_synth, _ = run(["dvc", "repro", "synth"], proj)
    runs = pd.read_csv(proj / "data/raw/synthetic/runs.csv", dtype=str, keep_default_na=False)
    n_samples = sum(pd.read_parquet(proj / "data/raw/synthetic" / f, columns=["t"]).shape[0] for f in runs["file"])
    print(f"synthetic dataset: {runs.participant.nunique()} participants, {len(runs)} runs, {n_samples / 1e6:.1f} M samples")
    print(f"hsc synth (dvc repro synth):              {t_synth:6.1f} s   (excluded from the targets)")
    stages = [s for s in yaml.safe_load((proj / "dvc.yaml").read_text())["stages"] if s not in ("code", "synth")]

    # raw logs -> report, cold: no per-run cache, no figure store, no outputs
    remove_outputs(proj)
    times.write_text("")
    t_dvc, _ = run(["dvc", "repro"], proj, shim_env)
    per_stage = dict(line.split() for line in times.read_text().splitlines())
    print(f"raw logs -> report, dvc repro (cold):     {t_dvc:6.1f} s   (target <= 45 s)")
    print(f"    each stage's process: {', '.join(f'{k} {float(v):.1f}' for k, v in per_stage.items())};"
          f" DVC itself {t_dvc - sum(float(v) for v in per_stage.values()):.1f} s")
    t_noop, log = run(["dvc", "repro"], proj)
    assert re.findall(r"Running stage '([^']+)'", log) == ["code"], log  # only the always-run code stamps
    print(f"dvc repro, nothing changed:               {t_noop:6.1f} s   (target < 10 s)")

    remove_outputs(proj)
    t_run, log = run(["hsc", "run", "--force", *stages], proj)
    print(f"raw logs -> report, hsc run (cold):       {t_run:6.1f} s   (target <= 45 s)")
    print(f"    each stage: {stage_times(log)}")

    # the record of every stage (dvc.lock in a DVC project, shared with dvc repro): an
    # add-participant then re-runs only what the participant changes. That run regenerates the
    # synthetic logs (new modification times, same bytes): ingesting once more re-records their
    # digests, as a lab's logs, written once, are
    run(["hsc", "run"], proj)
    run(["hsc", "run", "--force", "ingest"], proj)
    mine = runs[(runs.participant == runs.participant.iloc[0]) & (runs.day == "1")]
    incoming = proj / "incoming"
    incoming.mkdir(exist_ok=True)
    for f in mine["file"]:
        shutil.copy(proj / "data/raw/synthetic" / f, incoming / Path(f).name)
    mine.assign(file=[Path(f).name for f in mine["file"]]).drop(columns=["participant"]).to_csv(incoming / "runs.csv", index=False)
    add = ["hsc", "add-participant", "--id", "9001", "--group", "R3L5", "--logs", str(incoming)]
    t_add, log = run(add, proj)
    print(f"add one participant ({len(mine)} logs), hsc add-participant: {t_add:5.1f} s   (target <= 8 s)")
    print(f"    each stage: {stage_times(log)}")

    shutil.rmtree(proj / "data/raw/added/9001")
    run(["dvc", "repro"], proj)  # back to the dataset without the participant, under DVC
    t_add1, _ = run([*add, "--no-run"], proj)
    times.write_text("")
    t_add2, log = run(["dvc", "repro"], proj, shim_env)
    ran = re.findall(r"Running stage '([^']+)'", log)
    print(f"add one participant, --no-run + dvc repro: {t_add1 + t_add2:5.1f} s   (validate {t_add1:.1f} s; stages re-run: {', '.join(ran)})")
    per_stage = dict(line.split() for line in times.read_text().splitlines())
    print(f"    each stage's process: {', '.join(f'{k} {float(v):.1f}' for k, v in per_stage.items())};"
          f" DVC itself {t_add2 - sum(float(v) for v in per_stage.values()):.1f} s")
    if not args.keep:
        shutil.rmtree(proj)
    shutil.rmtree(times.parent, ignore_errors=True)


if __name__ == "__main__":
    main()
