"""Benchmark: a no-op `hsc run` (everything up to date) against the interpreter's own start-up, in one run.

Run it in a project whose pipeline has been run once (`hsc run` or `dvc repro`, e.g. the demo:
about five minutes). Measures, each as the median of --repeat fresh interpreters (as a user's
shell starts them), in this order and interleaved so that machine load affects all alike:

* `python -c pass` (the floor);
* `hsc --version` (`python -m pipeline.cli --version`: the CLI's imports);
* `hsc run` with nothing to do (`python -m pipeline.cli run`; target <= 1 s, issue 25): it
  loads and validates params.yaml once, assembles the stage graph, checks the code stamps,
  reads the record (dvc.lock in a DVC project, else .hsc/lock.yaml: pipeline/workflow/record.py)
  and compares every stage's command, params sections and the MD5 of its dependencies and
  outputs (by size and modification time, :class:`pipeline.cache.DigestRecord`) with it.

The run must end with "nothing to do", else the numbers would time real work (the script
stops); and it must not import dvc (checked once with `python -X importtime`).

    python benchmarks/bench_noop_run.py [--project .] [--repeat 7] [--code CHECKOUT]
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _time(cmd: list[str], cwd: Path, env: dict) -> tuple[float, str]:
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True)
    elapsed = time.perf_counter() - t0
    if proc.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed:\n{proc.stdout}\n{proc.stderr}")
    return elapsed, proc.stdout + proc.stderr


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--project", default=".", help="a project whose pipeline is up to date (default: .)")
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--code", default=str(ROOT), help="folder of the pipeline code to time (default: this checkout)")
    args = ap.parse_args()
    project = Path(args.project).resolve()
    env = {**os.environ, "PYTHONPATH": str(Path(args.code).resolve()), "HSC_PROGRESS": "0"}
    commands = {
        "python -c pass": [sys.executable, "-c", "pass"],
        "hsc --version": [sys.executable, "-m", "pipeline.cli", "--version"],
        "hsc run (no-op)": [sys.executable, "-m", "pipeline.cli", "run"],
    }
    _, out = _time(commands["hsc run (no-op)"], project, env)  # warm the OS caches and the MD5 record
    if "nothing to do" not in out:
        sys.exit(f"`hsc run` in {project} had work to do; run it once first:\n{out}")
    _, out = _time([sys.executable, "-X", "importtime", "-m", "pipeline.cli", "run"], project, env)
    imported = {line.rsplit("|", 1)[-1].strip().split(".")[0] for line in out.splitlines() if line.startswith("import time:")}
    print(f"dvc imported by the no-op run: {'yes' if 'dvc' in imported else 'no'}")
    times: dict[str, list[float]] = {name: [] for name in commands}
    for _ in range(args.repeat):
        for name, cmd in commands.items():
            times[name].append(_time(cmd, project, env)[0])
    print(f"project: {project}, code: {env['PYTHONPATH']} ({args.repeat} runs each, median; min)")
    for name, values in times.items():
        print(f"  {name:<18} {statistics.median(values):6.3f} s  (min {min(values):.3f} s)")
    noop = statistics.median(times["hsc run (no-op)"])
    print(f"  no-op run beyond `python -c pass`: {noop - statistics.median(times['python -c pass']):.3f} s; "
          f"target <= 1 s: {'met' if noop <= 1.0 else 'NOT met'}")


if __name__ == "__main__":
    main()
