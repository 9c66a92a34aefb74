"""Adding one participant to a lab's project (issue 23's target: <= 15 s on 2 cores).

The project is the second lab shape of the tests (tests/experiment/lab_shapes.py:
``two_groups_world``: hcr 3 x ff 3, a manual session, world-frame logs rotated by 143 degrees
in ``;`` + decimal-comma + units-row cp1252 CRLF text, a centreline file in the same format),
scaled to 16 participants (novice 10, expert 6), made with ``hsc init`` and run once by
``hsc run``. Then one participant with 12 logs (a manual run, a training run, 9 conditions
and a second trial of one) and their questionnaire answers is added by
``hsc add-participant --questionnaires`` (validate, then re-run what changed). All logs are
SYNTHETIC. Printed, measured in this one run: the cold ``hsc run``, the add, the add's stage
times, and the ratio add / cold run.

    python benchmarks/bench_add_participant_lab.py [--keep DIR]
"""

from __future__ import annotations

import argparse
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from tests.experiment.lab_shapes import (  # noqa: E402
    SHAPES, drive, write_log, hsc_command, make_project, participant_runs, questionnaires, road, with_participants)

STAGE_TIME = re.compile(r"^\[(\w+)\] done in ([0-9.]+) s", re.M)


def timed(args: list[str], cwd: Path) -> tuple[float, str]:
    t0 = time.perf_counter()
    proc = subprocess.run([*hsc_command(), *args], cwd=cwd, capture_output=True, text=True,
                          env={**__import__("os").environ, "HSC_PROGRESS": "0"})
    dt = time.perf_counter() - t0
    if proc.returncode != 0:
        sys.exit(f"hsc {' '.join(args)} failed:\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}")
    return dt, proc.stdout + proc.stderr


def incoming_participant(shape, folder: Path, participant: str, group: str) -> int:
    """The new participant's folder as a lab hands it over: logs, runs.csv, questionnaires.csv."""
    rng = np.random.default_rng(99)
    rows = participant_runs(shape, participant, folder, rng)
    first = shape.conditions()[0]  # a second trial of the first condition: the 12th log
    gain = float(first[shape.roles["gain"]])
    rel = write_log(shape, road(), folder, f"{participant}_c00_t2", drive(shape, road(), None, True, gain, rng))
    rows.append({"file": rel, "participant": participant, "day": shape.haptic_day, **first, "trial": 2, "training": 0})
    pd.DataFrame(rows).drop(columns="participant").to_csv(folder / "runs.csv", index=False)
    answers = questionnaires(with_participants(shape, {group: 1}))
    answers.assign(participant=participant).to_csv(folder / "questionnaires.csv", index=False)
    return len(rows)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--keep", default=None, help="project folder to keep (default: a temporary folder, removed)")
    args = ap.parse_args()
    base = Path(args.keep) if args.keep else Path(tempfile.mkdtemp(prefix="bench_add_lab_"))
    base.mkdir(parents=True, exist_ok=True)
    shape = with_participants(SHAPES["two_groups_world"], {"novice": 10, "expert": 6})
    try:
        proj = make_project(shape, base / "lab")
        t_cold, _ = timed(["run"], proj)
        incoming = base / "incoming"
        n_logs = incoming_participant(shape, incoming, "novice11", "novice")
        t_add, log = timed(["add-participant", "--id", "novice11", "--group", "novice", "--logs", str(incoming)], proj)
        print(f"lab project: {len(shape.participants)} participants, hcr 3 x ff 3, world-frame ';' decimal-comma cp1252 logs (SYNTHETIC)")
        print(f"hsc run, cold:                                   {t_cold:6.1f} s")
        print(f"hsc add-participant ({n_logs} logs + answers):        {t_add:6.1f} s   (target <= 15 s)")
        print(f"  stages: {', '.join(f'{n} {float(t):.1f}' for n, t in STAGE_TIME.findall(log))}")
        print(f"ratio add / cold run: {t_add / t_cold:.2f}")
    finally:
        if not args.keep:
            shutil.rmtree(base, ignore_errors=True)


if __name__ == "__main__":
    main()
